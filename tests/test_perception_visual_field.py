"""Visual field (Eqs. 6-8) and the top-down prior on synthetic grids where the answer is known."""

from __future__ import annotations

import numpy as np
import pytest

from selfdisc_gym.wrappers import TopDownConfig, VisualField, VisualFieldConfig
from selfdisc_gym.wrappers.visual_field import combine_top_down, line_prior, shift

GRID = (24, 32)


def _blob(col: int, row: int = 10, size: int = 4) -> np.ndarray:
    v = np.zeros(GRID)
    v[row : row + size, col : col + size] = 1.0
    return v


def test_shift_moves_content_and_fills_the_border() -> None:
    g = np.arange(12.0).reshape(3, 4)
    right = shift(g, 0, 1, 0.5)
    np.testing.assert_array_equal(right[:, 1:], g[:, :-1])
    assert np.all(right[:, 0] == 0.5)
    up = shift(g, -1, 0, 0.5)
    np.testing.assert_array_equal(up[:-1], g[1:])
    assert np.all(up[-1] == 0.5)


def test_no_evidence_keeps_p_self_at_one_half() -> None:
    vf = VisualField(GRID)
    for _ in range(200):
        p = vf.update(np.zeros(GRID), 0.0)  # still node, still body: no evidence either way
    np.testing.assert_allclose(p, 0.5, atol=1e-9)
    np.testing.assert_allclose(vf.p_w.sum(axis=0), 1.0)


def test_printed_form_drifts_from_one_half_without_evidence() -> None:
    vf = VisualField(GRID, VisualFieldConfig(printed_form=True))
    for _ in range(50):
        p = vf.update(np.zeros(GRID), 0.01)
    assert p[5:-5, 5:-5].max() < 0.4  # why METHOD.md keeps this form behind a flag


STEPS = 115  # the blob moves one node (5 px) every 5 frames, 1 px per frame like the simulated arm


def _col(k: int) -> int:
    return 2 + k // 5


def test_blob_moving_with_the_body_becomes_self_and_learns_its_direction() -> None:
    vf = VisualField(GRID)
    for k in range(STEPS):
        p = vf.update(_blob(_col(k)), 0.99)  # to the right while the arm moves
    col = _col(STEPS - 1)
    assert p[10:14, col : col + 4].mean() > 0.9
    w = vf.p_w[:, 10:14, col : col + 4].mean(axis=(1, 2))
    # with the slow-motion prior (motion_rate) "stay" keeps most mass; among the moves right wins
    assert w[4] == w[1:].max() and w[4] > 1.2 * w[3]


def test_self_belief_leaves_the_trail_of_a_moving_arm() -> None:
    vf = VisualField(GRID)
    for k in range(STEPS):
        p = vf.update(_blob(_col(k)), 0.99)
    trail = p[10:14, 4:14]  # nodes the blob left 50 to 100 frames ago, still while the arm moves
    assert trail.mean() < 0.4


def test_blob_moving_while_the_body_is_still_becomes_out() -> None:
    vf = VisualField(GRID)
    for k in range(STEPS):
        p = vf.update(_blob(_col(k)), 0.0)
    col = _col(STEPS - 1)
    assert p[10:14, col : col + 4].mean() < 0.2
    assert abs(p[0:4, 0:4].mean() - 0.5) < 1e-9  # far away nothing changes


def test_self_belief_persists_while_everything_is_still() -> None:
    vf = VisualField(GRID)
    for k in range(STEPS):
        vf.update(_blob(_col(k)), 0.99)
    col = _col(STEPS - 1)
    before = vf.p_self[10:14, col : col + 4].mean()
    for _ in range(60):
        p = vf.update(np.zeros(GRID), 0.01)
    assert p[10:14, col : col + 4].mean() > 0.6 and before > 0.9


def test_line_prior_peaks_on_the_segment_and_is_zero_without_an_end_effector() -> None:
    pe = line_prior((120, 160), (0.0, 120.0), np.array([80.0, 40.0]), sigma_px=8.0)
    assert pe[int(120 - 40.5), 40] > 0.9  # on the line half way
    assert pe[5, 150] < 1e-3
    assert not line_prior((120, 160), (0.0, 120.0), np.array([np.nan, 3.0]), 8.0).any()


def test_combined_map_is_w_p_s_plus_one_minus_w_p_e() -> None:
    cfg = TopDownConfig(weight=0.7)
    out = combine_top_down(np.full((2, 2), 0.5), np.array([[0.0, 1.0], [0.2, 0.8]]), cfg)
    np.testing.assert_allclose(out, 0.7 * 0.5 + 0.3 * np.array([[0.0, 1.0], [0.2, 0.8]]))


def test_bad_configuration_names_the_field() -> None:
    with pytest.raises(ValueError, match="p_a"):
        VisualFieldConfig(p_a=(0.5, 0.5, 0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="weight"):
        TopDownConfig(weight=1.5)
    with pytest.raises(ValueError, match="shape"):
        VisualField(GRID).update(np.zeros((3, 3)), 0.5)
