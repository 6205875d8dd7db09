"""Touch (Eq. 2): noisy-OR over cells of force and proximity models."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers import TouchConfig, touch_probability


def test_noise_on_many_untouched_cells_stays_at_the_prior() -> None:
    rng = np.random.default_rng(0)
    cfg = TouchConfig()
    for _ in range(50):
        force = np.abs(rng.normal(0.0, 0.05, 200))  # noise well under force_low = 0.3 N
        prox = np.clip(rng.normal(0.2, 0.1, 200), 0, 0.8)
        assert touch_probability(force, prox, cfg) == pytest.approx(cfg.prior)


def test_one_pressed_cell_means_touch() -> None:
    force = np.zeros(50)
    force[7] = 2.0
    assert touch_probability(force, np.zeros(50)) > 0.9


def test_saturated_proximity_catches_a_light_object_without_force() -> None:
    prox = np.zeros(50)
    prox[3] = 1.0
    assert touch_probability(np.zeros(50), prox) > 0.85
    assert touch_probability(np.zeros(50), np.zeros(50)) < 0.02


def test_force_and_proximity_combine_as_noisy_or() -> None:
    cfg = TouchConfig()
    f = np.zeros(10)
    f[0] = 0.9  # half way up the force ramp
    p = np.zeros(10)
    p[1] = 0.945  # half way up the proximity ramp
    qf = 1 - cfg.force_p_max * 0.5
    qp = 1 - cfg.proximity_p_max * 0.5
    expected = 1 - (1 - cfg.prior) * qf * qp
    assert touch_probability(f, p, cfg) == pytest.approx(expected)


def test_nan_cells_are_ignored() -> None:
    force = np.zeros(20)
    force[2] = np.nan
    prox = np.zeros(20)
    prox[5] = np.nan
    assert touch_probability(force, prox) == pytest.approx(TouchConfig().prior)
    force[4] = 2.0
    assert touch_probability(force, prox) > 0.9


def test_absent_signals_mean_the_prior_only() -> None:
    assert touch_probability(None, None) == pytest.approx(TouchConfig().prior)


def test_bad_thresholds_are_rejected() -> None:
    with pytest.raises(ValueError, match="force_low < force_high"):
        TouchConfig(force_low=2.0, force_high=1.0)
