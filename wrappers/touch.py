"""Eq. 2: arm touching, noisy-OR fusion of per-cell force and proximity models into P(T).

Read as in docs/METHOD.md "Signals":

    P(T) = 1 - (1 - P(T_prior)) * prod_i q_f(i) * q_p(i)

where q_f(i) = P(C_f_i | not T) and q_p(i) = P(C_p_i | not T) say how much cell i's force (resp.
proximity) reading looks like an untouched cell's. Each q is exactly 1 below a lower threshold and
falls linearly to 1 - p_max at an upper threshold, so noise on many untouched cells cannot add up to a
false touch. Proximity saturates (1) on contact and so catches light objects the force sensor misses.
Non-finite readings are ignored (their q is 1).

The protoobject and usability layers read the touch of the current *episode*: the largest P(T) of the
last ``hold_frames`` frames, since a pushed object keeps moving for a moment after the contact ends
(the effect follows the cause) and must not then be taken for self (a declared choice).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .validation import FINITE, OPEN_PROBABILITY, Int, Real, Rule, validate

__all__ = ["TouchConfig", "touch_probability"]


@dataclass(frozen=True)
class TouchConfig:
    """Per-cell force / proximity models and prior of Eq. 2."""

    prior: float = 0.01  # P(T_prior), touching with no cell evidence; chosen, see docs/METHOD.md "Left open"
    force_low: float = 0.3  # N: below this a cell's force reads as untouched (q_f = 1); chosen, idem
    force_high: float = 1.5  # N: at and above this q_f = 1 - force_p_max; chosen, idem
    force_p_max: float = 0.95  # strength of one cell's force evidence; chosen, idem
    proximity_low: float = 0.9  # proximity below this reads as untouched (q_p = 1); chosen, idem
    proximity_high: float = 0.99  # saturation level meaning contact; docs/METHOD.md "Signals", value chosen
    proximity_p_max: float = 0.9  # strength of one cell's proximity evidence; chosen, idem
    hold_frames: int = 10  # layers 2-3 read max P(T) over this many frames (a touch episode); chosen

    RULES: ClassVar[dict[str, Rule]] = {
        "prior": Real(0.0, 1.0, hi_open=True),
        "force_low": FINITE,
        "force_high": FINITE,
        "force_p_max": OPEN_PROBABILITY,
        "proximity_low": FINITE,
        "proximity_high": FINITE,
        "proximity_p_max": OPEN_PROBABILITY,
        "hold_frames": Int(1, 100_000),
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("force_low", "force_high", True),
        ("proximity_low", "proximity_high", True),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


def _q_untouched(x: np.ndarray, low: float, high: float, p_max: float) -> np.ndarray:
    ramp = ((x - low) / (high - low)).clip(0.0, 1.0)
    q = 1.0 - p_max * ramp
    return np.where(np.isfinite(x), q, 1.0)


def touch_probability(
    force: np.ndarray | None, proximity: np.ndarray | None, config: TouchConfig | None = None
) -> float:
    """Eq. 2: P(T | C_p, C_f) for one frame; either signal may be None (absent)."""
    cfg = config or TouchConfig()
    log_q = 0.0
    if force is not None:
        f = np.asarray(force, dtype=np.float64).reshape(-1)
        log_q += float(np.log(_q_untouched(f, cfg.force_low, cfg.force_high, cfg.force_p_max)).sum())
    if proximity is not None:
        p = np.asarray(proximity, dtype=np.float64).reshape(-1)
        q = _q_untouched(p, cfg.proximity_low, cfg.proximity_high, cfg.proximity_p_max)
        log_q += float(np.log(q).sum())
    return float(1.0 - (1.0 - cfg.prior) * np.exp(log_q))
