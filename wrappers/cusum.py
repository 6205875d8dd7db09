"""Eq. 1: arm moving, a two-sided CUSUM mean-change detector per channel and the recursive P(B_M).

Each channel (one accelerometer axis of one skin cell, or one joint velocity) runs the detector of
the paper's section III-A, with the reading fixed in docs/METHOD.md "Signals":

    z   = (x - mu) / sigma
    g+ <- max(0, g+ + z - nu),   g- <- max(0, g- - z - nu),   alarm when g+ > h or g- > h

mu and sigma^2 start from a first window of samples; after an alarm both sums reset and
mu = mean(window), sigma^2 = max(var(window), MIN_VARIANCE) are re-estimated from a ring buffer of
the latest ``window`` samples (the paper's double-linked queue, footnote 3). With ``refresh_quiet``
(a declared choice) the statistics are also re-estimated after ``window`` samples without an alarm:
a variance estimated while the arm moved is inflated by the motion itself and would otherwise blind
the detector to the next onset once the arm has stopped. The detector works on the samples
themselves, not on their increments.

Eq. 1 then fuses the per-channel alarms, assumed independent, in a recursive binary Bayes filter:

    P(B_M^k) ∝ prod_i P(change_i | B_M^k) * P(B_M^{k-1})

where change_i = 1 while channel i alarmed within the last ``hold`` samples (a short persistence, a
declared choice: alarms are sparse in time even while the arm moves), with a small switching
probability before each update (the paper's identity transition locks the
belief at 0 or 1) and the belief clamped to [p_min, p_max]. All channels are processed at once with
numpy; a non-finite sample is ignored on its channel (it neither enters the window nor alarms).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .validation import FLAG, NON_NEGATIVE, OPEN_PROBABILITY, POSITIVE, PROBABILITY, Int, Rule, validate

__all__ = ["MotionConfig", "CusumDetector", "ArmMotionFilter"]


@dataclass(frozen=True)
class MotionConfig:
    """Parameters of the CUSUM detector and of the P(B_M) filter (Eq. 1)."""

    window: int = 6  # samples in the initial / re-estimation window; chosen, see docs/METHOD.md "Left open"
    h: float = 6.0  # alarm threshold on g+ / g- (in sigmas); chosen, see docs/METHOD.md "Left open"
    nu: float = 1.0  # drift subtracted per sample (in sigmas); chosen, see docs/METHOD.md "Left open"
    refresh_quiet: bool = True  # also re-estimate after `window` quiet samples; chosen, module docstring
    min_variance: float = 1e-4  # MIN_VARIANCE floor of sigma^2 (signal units^2); paper fn. 3, value chosen
    hold: int = 1  # change_i = 1 while channel i alarmed within the last `hold` samples; chosen, idem
    p_change_moving: float = 0.05  # P(change_i = 1 | B_M = 1) per channel; chosen, see docs/METHOD.md "Left open"
    p_change_still: float = 0.04  # P(change_i = 1 | B_M = 0) per channel (held false alarms); chosen, idem
    max_channel_evidence: float = 8.0  # cap on |log-likelihood ratio| summed over channels per frame; chosen
    p_switch: float = 0.02  # P(B_M^k != B_M^{k-1}); docs/METHOD.md "Signals" (small switching probability)
    p_min: float = 0.01  # lower clamp of P(B_M); docs/METHOD.md "Signals"
    p_max: float = 0.99  # upper clamp of P(B_M); docs/METHOD.md "Signals"
    prior: float = 0.5  # P(B_M) before any sample; chosen (no knowledge)

    RULES: ClassVar[dict[str, Rule]] = {
        "window": Int(2, 100_000),
        "h": POSITIVE,
        "nu": NON_NEGATIVE,
        "refresh_quiet": FLAG,
        "min_variance": POSITIVE,
        "hold": Int(1, 100_000),
        "p_change_moving": OPEN_PROBABILITY,
        "p_change_still": OPEN_PROBABILITY,
        "max_channel_evidence": POSITIVE,
        "p_switch": PROBABILITY,
        "p_min": OPEN_PROBABILITY,
        "p_max": OPEN_PROBABILITY,
        "prior": PROBABILITY,
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("p_min", "p_max", False),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


class CusumDetector:
    """Two-sided CUSUM with windowed re-estimation, vectorised over ``n_channels`` channels."""

    def __init__(self, n_channels: int, config: MotionConfig | None = None) -> None:
        if n_channels < 1:
            raise ValueError(f"CusumDetector needs at least one channel, got {n_channels}")
        self.config = config or MotionConfig()
        self.n_channels = int(n_channels)
        self.reset()

    def reset(self) -> None:
        """Forget the window, the statistics and the sums."""
        w, n = self.config.window, self.n_channels
        self._buf = np.full((w, n), np.nan)
        self._idx = 0
        self._n_valid = np.zeros(n, dtype=np.int64)
        self.ready = np.zeros(n, dtype=bool)
        self.mu = np.zeros(n)
        self.sigma = np.ones(n)
        self.g_pos = np.zeros(n)
        self.g_neg = np.zeros(n)
        self._quiet = np.zeros(n, dtype=np.int64)

    def _estimate(self, channels: np.ndarray) -> None:
        cols = self._buf[:, channels]
        finite = np.isfinite(cols)
        if finite.all():  # the usual case: the same sums without the masking
            mean = cols.sum(axis=0) / len(cols)
            var = ((cols - mean) ** 2).sum(axis=0) / len(cols)
        else:
            cnt = np.maximum(np.sum(finite, axis=0), 1)
            mean = np.where(finite, cols, 0.0).sum(axis=0) / cnt
            var = (np.where(finite, (cols - mean) ** 2, 0.0)).sum(axis=0) / cnt
        self.mu[channels] = mean
        self.sigma[channels] = np.sqrt(np.maximum(var, self.config.min_variance))

    def update(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Feed one sample per channel; return (alarm, usable) boolean arrays of shape (n_channels,).

        ``usable`` marks channels whose statistics are initialised and whose sample was finite.
        """
        x = np.asarray(x, dtype=np.float64).reshape(-1)
        if x.shape[0] != self.n_channels:
            raise ValueError(f"CusumDetector expected {self.n_channels} channels, got {x.shape[0]}")
        cfg = self.config
        finite = np.isfinite(x)
        all_finite = bool(finite.all())
        self._buf[self._idx] = x if all_finite else np.where(finite, x, np.nan)
        self._idx = (self._idx + 1) % cfg.window
        self._n_valid += finite
        usable = self.ready & finite
        newly = ~self.ready & (self._n_valid >= cfg.window)
        if newly.any():
            self._estimate(np.flatnonzero(newly))
            self.ready |= newly
        z = np.where(usable, ((x if all_finite else np.where(finite, x, 0.0)) - self.mu) / self.sigma, 0.0)
        self.g_pos = np.where(usable, np.maximum(0.0, self.g_pos + z - cfg.nu), self.g_pos)
        self.g_neg = np.where(usable, np.maximum(0.0, self.g_neg - z - cfg.nu), self.g_neg)
        alarm = usable & ((self.g_pos > cfg.h) | (self.g_neg > cfg.h))
        self._quiet = np.where(alarm, 0, self._quiet + usable)
        self.g_pos[alarm] = 0.0
        self.g_neg[alarm] = 0.0
        # alarmed and stale channels re-estimated in one call: each channel's statistics are its own
        # column's (the same numbers whichever columns are estimated with it)
        again = alarm
        if cfg.refresh_quiet:
            stale = self._quiet >= cfg.window
            self._quiet[stale] = 0
            again = alarm | stale
        if again.any():
            self._estimate(np.flatnonzero(again))
        return alarm, usable


class ArmMotionFilter:
    """P(B_M): the recursive Bayes filter of Eq. 1 over the CUSUM alarms of all channels."""

    def __init__(self, n_channels: int, config: MotionConfig | None = None) -> None:
        self.config = config or MotionConfig()
        self.detector = CusumDetector(n_channels, self.config)
        cfg = self.config
        self._llr_alarm = float(np.log(cfg.p_change_moving / cfg.p_change_still))
        self._llr_quiet = float(np.log((1 - cfg.p_change_moving) / (1 - cfg.p_change_still)))
        self.reset()

    @property
    def n_channels(self) -> int:
        return self.detector.n_channels

    def reset(self) -> None:
        self.detector.reset()
        self.p = float(self.config.prior)
        self.last_alarms = np.zeros(self.detector.n_channels, dtype=bool)
        self._since_alarm = np.full(self.detector.n_channels, 1 << 30, dtype=np.int64)

    def update(self, x: np.ndarray) -> float:
        """Feed one sample per channel and return the posterior P(B_M = 1)."""
        cfg = self.config
        alarm, usable = self.detector.update(x)
        self.last_alarms = alarm
        self._since_alarm = np.where(alarm, 0, self._since_alarm + 1)
        change = usable & (self._since_alarm < cfg.hold)
        n_alarm = int(change.sum())
        n_quiet = int(usable.sum()) - n_alarm
        llr = n_alarm * self._llr_alarm + n_quiet * self._llr_quiet
        llr = min(max(llr, -cfg.max_channel_evidence), cfg.max_channel_evidence)  # a float: no numpy call
        prior = self.p * (1 - cfg.p_switch) + (1 - self.p) * cfg.p_switch
        logit = np.log(prior / (1 - prior)) + llr
        post = 1.0 / (1.0 + np.exp(-logit))
        self.p = float(min(max(post, cfg.p_min), cfg.p_max))  # np.clip's number, without a numpy call
        return self.p
