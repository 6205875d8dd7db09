"""CUSUM (Eq. 1) and P(B_M) on synthetic signals where the answer is known."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.wrappers import ArmMotionFilter, CusumDetector, MotionConfig


def test_step_alarms_within_three_samples_of_the_step() -> None:
    rng = np.random.default_rng(0)
    delays = []
    for _ in range(20):
        det = CusumDetector(1)
        x = np.concatenate([rng.normal(0.0, 0.05, 100), rng.normal(0.5, 0.05, 30)])
        first = None
        for k, xi in enumerate(x):
            alarm, _ = det.update(np.array([xi]))
            if alarm[0] and first is None and k >= 100:
                first = k
        assert first is not None
        delays.append(first - 100)
    assert max(delays) <= 3, delays


def test_false_alarm_rate_on_stationary_noise_is_below_one_in_100() -> None:
    """Bound: 1e-2 per channel and sample, half the P(change | still) = 0.02 the filter assumes (the
    10-sample window makes sigma itself noisy, hence a rate well above a known-sigma CUSUM's)."""
    rng = np.random.default_rng(1)
    n, steps = 60, 3000
    det = CusumDetector(n)
    x = rng.normal(9.81, 0.02, (steps, n))
    alarms = sum(int(det.update(row)[0].sum()) for row in x)
    rate = alarms / (n * (steps - det.config.window))
    assert rate < 1e-2, rate
    assert rate < det.config.p_change_still / 2


def test_variance_floor_applies_to_a_constant_signal() -> None:
    cfg = MotionConfig(min_variance=1e-4)
    det = CusumDetector(3, cfg)
    for _ in range(40):
        alarm, _ = det.update(np.array([1.0, -2.0, 0.0]))
        assert not alarm.any()
    np.testing.assert_allclose(det.sigma, np.sqrt(1e-4))
    np.testing.assert_allclose(det.mu, [1.0, -2.0, 0.0])


def test_statistics_are_re_estimated_from_the_window_after_an_alarm() -> None:
    det = CusumDetector(1, MotionConfig(window=10))  # short window to keep the signal short
    rng = np.random.default_rng(2)
    for xi in rng.normal(0.0, 0.05, 50):
        det.update(np.array([xi]))
    for xi in rng.normal(3.0, 0.05, 40):  # level change: repeated alarms until the window holds it
        det.update(np.array([xi]))
    assert abs(det.mu[0] - 3.0) < 0.1


def test_nan_samples_are_ignored_on_their_channel() -> None:
    rng = np.random.default_rng(3)
    det = CusumDetector(2)
    for xi in rng.normal(0.0, 0.05, (30, 2)):
        det.update(xi)
    mu, gp = det.mu.copy(), det.g_pos.copy()
    alarm, usable = det.update(np.array([np.nan, 0.0]))
    assert not alarm[0] and not usable[0] and usable[1]
    assert det.mu[0] == mu[0] and det.g_pos[0] == gp[0]
    assert np.isfinite(det.mu).all() and np.isfinite(det.sigma).all()


def _fig2_signal(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Skin-like accelerometer channels: gravity + noise when still, drifting orientation when moving."""
    pattern = [(0, 90), (1, 90), (0, 60), (1, 120), (0, 90)]
    rows, moving = [], []
    base = rng.normal(0.0, 5.0, n)
    phase = rng.uniform(0, 2 * np.pi, n)
    t = 0
    for mv, length in pattern:
        for _ in range(length):
            level = base + (2.0 * np.sin(0.15 * t + phase) if mv else 0.0)
            if mv:
                t += 1
            rows.append(level + rng.normal(0.0, 0.03, n))
            moving.append(mv)
        if not mv:
            base = rows[-1] - rng.normal(0.0, 0.03, n)  # the arm stops where it is
    return np.array(rows), np.array(moving, dtype=bool)


def test_p_body_moving_follows_a_moving_still_pattern_like_fig2() -> None:
    rng = np.random.default_rng(4)
    x, moving = _fig2_signal(rng, 36)
    filt = ArmMotionFilter(x.shape[1])
    p = np.array([filt.update(row) for row in x])
    assert p.min() >= 0.01 - 1e-12 and p.max() <= 0.99 + 1e-12
    # ignore 2 windows after each change (the re-estimation lag after a stop) and the first 3 windows
    settled = np.ones(len(p), dtype=bool)
    for k in np.flatnonzero(np.diff(moving.astype(int)) != 0) + 1:
        settled[k : k + 20] = False
    settled[:30] = False
    assert p[settled & moving].mean() > 0.9
    assert p[settled & ~moving].mean() < 0.1
    acc = np.mean((p[settled] > 0.5) == moving[settled])
    assert acc > 0.9, acc


def test_bad_configuration_is_rejected_with_the_field_name() -> None:
    with pytest.raises(ValueError, match="window"):
        MotionConfig(window=1)
    with pytest.raises(ValueError, match="channels"):
        CusumDetector(3).update(np.zeros(4))
