"""Visual field (Eqs. 6-8, visual_field.py) on synthetic grids where the answer is known."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers import NodeGrid, VisualField, VisualFieldConfig
from selfdisc_gym.wrappers.visual_field import _DIRS, padded_shift_index

GRID = (24, 32)


def _blob(col: int, row: int = 10, size: int = 4) -> np.ndarray:
    v = np.zeros(GRID)
    v[row : row + size, col : col + size] = 1.0
    return v


def _shift(grid: np.ndarray, dr: int, dc: int, fill: float) -> np.ndarray:
    """T_d by slicing: the content of ``grid`` moved by (dr, dc) nodes, vacated nodes ``fill``."""
    out = np.full_like(grid, fill)
    h, w = grid.shape
    out[max(0, dr) : h - max(0, -dr), max(0, dc) : w - max(0, -dc)] = grid[
        max(0, -dr) : h - max(0, dr), max(0, -dc) : w - max(0, dc)
    ]
    return out


def _take_shift(grid: np.ndarray, fill: float) -> np.ndarray:
    """T_d for every d as VisualField.update makes it: one take from the grid padded with ``fill``."""
    padded = np.full((grid.shape[0] + 2, grid.shape[1] + 2), fill)
    padded[1:-1, 1:-1] = grid
    return padded.take(padded_shift_index(grid.shape))


def test_shift_moves_content_and_fills_the_border() -> None:
    g = np.arange(12.0).reshape(3, 4)
    moved = _take_shift(g, 0.5)
    right = moved[_DIRS.index((0, 1))]
    np.testing.assert_array_equal(right[:, 1:], g[:, :-1])
    assert np.all(right[:, 0] == 0.5)
    up = moved[_DIRS.index((-1, 0))]
    np.testing.assert_array_equal(up[:-1], g[1:])
    assert np.all(up[-1] == 0.5)
    np.testing.assert_array_equal(moved[0], g)


def test_padded_shift_index_matches_slicing() -> None:
    rng = np.random.default_rng(0)
    grid = rng.random((7, 9))
    moved = _take_shift(grid, 0.5)
    for i, (dr, dc) in enumerate(_DIRS):
        np.testing.assert_array_equal(moved[i], _shift(grid, dr, dc, 0.5))


def test_padded_shift_index_rejects_long_moves() -> None:
    with pytest.raises(ValueError, match="at most one node"):
        padded_shift_index((4, 4), ((2, 0),))


def test_node_grid_covers_the_image_and_pools_and_upsamples_consistently() -> None:
    grid = NodeGrid((120, 160), 5)
    assert grid.shape == (24, 32)
    uu, vv = grid.centres()
    assert uu[0, 0] == 2.5 and vv[-1, -1] == 117.5
    assert NodeGrid((121, 160), 5).shape == (25, 32)  # a partial last row of nodes
    pix = np.zeros((120, 160), np.float32)
    pix[:, :80] = 1.0
    pooled = grid.pool(pix)
    np.testing.assert_array_equal(pooled[:, :16], 1.0)
    np.testing.assert_array_equal(pooled[:, 16:], 0.0)
    up = grid.upsample(pooled, (120, 160))
    assert up.shape == (120, 160) and up.dtype == np.float32
    np.testing.assert_allclose(up[:, :75], 1.0, atol=1e-6)
    np.testing.assert_allclose(up[:, 85:], 0.0, atol=1e-6)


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
    assert p[5:-5, 5:-5].max() < 0.4  # why docs/METHOD.md keeps this form behind a flag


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


def test_bad_configuration_names_the_field() -> None:
    with pytest.raises(ValueError, match="p_a"):
        VisualFieldConfig(p_a=(0.5, 0.5, 0.1, 0.1, 0.1))
    with pytest.raises(ValueError, match="shape"):
        VisualField(GRID).update(np.zeros((3, 3)), 0.5)


TABLE_LAB = np.array([60.0, 10.0, 20.0], dtype=np.float32)  # the background's colour, CIE Lab
ARM_LAB = np.array([40.0, -30.0, 40.0], dtype=np.float32)  # the blob's


def _arm_crossing_the_table(config: VisualFieldConfig) -> np.ndarray:
    """P(S) after the body moves over a still table for 40 frames, then the blob (the arm's colour)
    crosses it to the right for STEPS frames, with its motion evidence."""
    vf = VisualField(GRID, config)
    table = np.broadcast_to(TABLE_LAB, (*GRID, 3)).copy()
    for _ in range(40):
        vf.update(np.zeros(GRID), 0.99, table)
    for k in range(STEPS):
        blob = _blob(_col(k))
        colour = table.copy()
        colour[blob > 0] = ARM_LAB
        p = vf.update(blob, 0.99, colour)
    return p


def test_a_node_that_looks_as_it_did_when_out_leaves_the_arms_trail_at_once() -> None:
    col = _col(STEPS - 1)
    without = _arm_crossing_the_table(VisualFieldConfig(background_match=False))
    with_match = _arm_crossing_the_table(VisualFieldConfig())
    recent = (slice(10, 14), slice(col - 2, col))  # nodes the blob left 5 to 10 frames ago
    assert without[recent].mean() > 0.6  # the trail of Eqs. 6-8 alone
    assert with_match[recent].mean() < 0.1  # they look like the table again: out
    for p in (without, with_match):  # the blob itself stays self: it does not look like the table
        assert p[10:14, col : col + 4].mean() > 0.9


def test_a_reference_colour_is_learned_only_once_it_has_held() -> None:
    cfg = VisualFieldConfig()
    vf = VisualField(GRID, cfg)
    flicker = np.broadcast_to(TABLE_LAB, (*GRID, 3)).copy()
    for k in range(3 * cfg.reference_frames):  # believed out, but its colour changes every 10 frames
        flicker[0, 0] = TABLE_LAB if (k // 10) % 2 else ARM_LAB
        vf.update(np.zeros(GRID), 0.99, flicker)
    assert vf.p_self[0, 0] < cfg.reference_below and not vf.has_reference[0, 0]
    assert vf.has_reference[5, 5]  # a node that held its colour has one
    for _ in range(cfg.reference_frames + 1):
        vf.update(np.zeros(GRID), 0.99, flicker)
    assert vf.has_reference[0, 0]


def test_background_match_checks_the_colour_grid() -> None:
    with pytest.raises(ValueError, match="colour of shape"):
        VisualField(GRID).update(np.zeros(GRID), 0.5, np.zeros((*GRID, 2), dtype=np.float32))
    with pytest.raises(ValueError, match="match_distance"):
        VisualFieldConfig(match_distance=0.0)
