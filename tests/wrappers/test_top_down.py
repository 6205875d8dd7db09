"""The top-down prior P(E) and the combined map (section IV-C, top_down.py)."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers import LinePrior, NodeGrid, TopDown, TopDownConfig
from selfdisc_gym.wrappers.top_down import combine_top_down


def line_prior(shape: tuple[int, int], start: tuple[float, float], end: np.ndarray | None, sigma: float) -> np.ndarray:
    """``LinePrior`` on the pixel centres of an image of ``shape``."""
    vv, uu = np.mgrid[0 : shape[0], 0 : shape[1]].astype(np.float64)
    return LinePrior(uu + 0.5, vv + 0.5, start, sigma)(end)


def test_line_prior_peaks_on_the_segment_and_is_zero_without_an_end_effector() -> None:
    pe = line_prior((120, 160), (0.0, 120.0), np.array([80.0, 40.0]), 8.0)
    assert pe[int(120 - 40.5), 40] > 0.9  # on the line half way
    assert pe[5, 150] < 1e-3
    assert not line_prior((120, 160), (0.0, 120.0), np.array([np.nan, 3.0]), 8.0).any()
    assert not line_prior((120, 160), (0.0, 120.0), None, 8.0).any()


def test_line_prior_is_the_gaussian_of_the_distance_to_the_segment() -> None:
    # points beside the segment from (0, 0) to (10, 0): distance to the segment, not to the line
    u, v = np.array([5.0, -3.0, 14.0]), np.array([2.0, 0.0, 3.0])
    got = LinePrior(u, v, (0.0, 0.0), 2.0)(np.array([10.0, 0.0]))
    d2 = np.array([2.0**2, 3.0**2, 4.0**2 + 3.0**2])
    np.testing.assert_allclose(got, np.exp(-d2 / 8.0), rtol=1e-12)
    # a segment of length 0 is a point
    np.testing.assert_allclose(
        LinePrior(u, v, (0.0, 0.0), 2.0)(np.array([0.0, 0.0])), np.exp(-(u**2 + v**2) / 8.0), rtol=1e-12
    )


def test_combined_map_is_w_p_s_plus_one_minus_w_p_e() -> None:
    cfg = TopDownConfig(weight=0.7)
    out = combine_top_down(np.full((2, 2), 0.5), np.array([[0.0, 1.0], [0.2, 0.8]]), cfg)
    np.testing.assert_allclose(out, 0.7 * 0.5 + 0.3 * np.array([[0.0, 1.0], [0.2, 0.8]]))


def test_stack_prior_is_the_line_prior_on_the_nodes_and_the_self_masks() -> None:
    grid = NodeGrid((120, 160), 5)
    cfg = TopDownConfig()
    td = TopDown(grid, cfg)
    ee = np.array([100.0, 30.0])
    labels = np.zeros((120, 160), np.int32)
    labels[10:20, 140:150] = 3  # a self protoobject's mask far from the line
    labels[60:70, 10:20] = 2  # another segment, not self
    p_e = td.prior(ee, labels, np.array([3]), 4)
    uu, vv = grid.centres()
    line = LinePrior(uu, vv, (0.0, 120.0), cfg.sigma * 160)(ee)
    want = grid.upsample(cfg.floor + (cfg.line_peak - cfg.floor) * line, (120, 160))
    mask = labels == 3
    np.testing.assert_array_equal(p_e[~mask], want[~mask])
    np.testing.assert_array_equal(p_e[mask], cfg.mask_peak)
    assert p_e[100, 20] > 0.8 and p_e[5, 155] < cfg.floor + 0.01  # on the line, far from it
    pix, nodes = td.combine(np.full((120, 160), 0.2, np.float32), p_e)
    assert pix.dtype == np.float32 and nodes.shape == grid.shape
    w = cfg.weight
    np.testing.assert_allclose(pix, w * 0.2 + (1 - w) * p_e, rtol=1e-6)


def test_with_the_arm_chain_the_prior_follows_the_chain_not_the_line() -> None:
    grid = NodeGrid((120, 160), 5)
    cfg = TopDownConfig()
    td = TopDown(grid, cfg)
    chain = np.array([[-40.0, 150.0], [60.0, 110.0], [110.0, 40.0], [120.0, 60.0]])  # a bent arm
    labels = np.zeros((120, 160), np.int32)
    with_chain = td.prior(chain[-1], labels, np.zeros(0, int), 1, chain)
    line_only = td.prior(chain[-1], labels, np.zeros(0, int), 1)
    upper_arm = (112, 55)  # (row, column) on the upper arm, 20 px from the straight corner-to-hand line
    assert with_chain[upper_arm] > 0.85 and line_only[upper_arm] < 0.6
    far = (10, 10)  # nowhere near the arm
    assert with_chain[far] < cfg.floor + 0.01
    off = TopDown(grid, TopDownConfig(use_chain=False)).prior(chain[-1], labels, np.zeros(0, int), 1, chain)
    np.testing.assert_array_equal(off, line_only)


def test_bad_configuration_names_the_field() -> None:
    with pytest.raises(ValueError, match="weight"):
        TopDownConfig(weight=1.5)
