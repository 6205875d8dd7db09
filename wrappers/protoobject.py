"""Eq. 3: protoobject self, P(self) of each attended protoobject.

As docs/METHOD.md "Layer 2" reads it:

    P(S_k) ∝ (1 - P(T)) * sum_b P(O_M | B_M = b, S) P(B_M = b) * P(S_prev) + P(T) * P(S_prev)

and the same for Out, then normalised. While the arm touches something the protoobject's motion is
not evidence about self. O_M is soft (P(O_M) in [0, 1]) and is marginalised too. The low-level
evidence enters through the prior: before each update P(S_prev) is pulled towards the visual-field
P(S) under the protoobject's mask, P(S_prev) <- (1 - b) P(S_prev) + b * mean_mask P(S) with
b = beta (1 - P(T)): while touching, a pushed object moves with the arm in the visual field too.
A newly attended protoobject starts from that visual-field mean (``start_from_visual_field``, a
declared choice) rather than from 0.5, so a re-attended arm part is not taken for an unknown object.
The posterior is clamped to [p_min, p_max].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .validation import FLAG, OPEN_PROBABILITY, PROBABILITY, Rule, validate

__all__ = ["ProtoobjectConfig", "ProtoobjectSelf", "protoobject_self_update", "mean_under_labels"]


@dataclass(frozen=True)
class ProtoobjectConfig:
    """Parameters of the protoobject self layer (Eq. 3)."""

    p_move_self_body_moving: float = 0.8  # P(O_M=1 | B_M=1, S); chosen, see docs/METHOD.md "Left open"
    p_move_self_body_still: float = 0.05  # P(O_M=1 | B_M=0, S); chosen, idem
    p_move_out_body_moving: float = 0.1  # P(O_M=1 | B_M=1, Out); chosen, idem
    p_move_out_body_still: float = 0.1  # P(O_M=1 | B_M=0, Out); chosen, idem
    low_level_weight: float = 0.05  # beta: pull of the visual-field P(S) under the mask; chosen, idem
    prior: float = 0.5  # P(self) of a newly attended protoobject without visual-field start; chosen
    start_from_visual_field: bool = True  # a new protoobject starts at the mean P(S) under its mask; chosen
    p_min: float = 0.01  # lower clamp; chosen (as P(B_M), docs/METHOD.md "Signals")
    p_max: float = 0.99  # upper clamp; chosen, idem

    RULES: ClassVar[dict[str, Rule]] = {
        "p_move_self_body_moving": OPEN_PROBABILITY,
        "p_move_self_body_still": OPEN_PROBABILITY,
        "p_move_out_body_moving": OPEN_PROBABILITY,
        "p_move_out_body_still": OPEN_PROBABILITY,
        "low_level_weight": PROBABILITY,
        "prior": PROBABILITY,
        "start_from_visual_field": FLAG,
        "p_min": PROBABILITY,
        "p_max": PROBABILITY,
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("p_min", "p_max", False),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


def protoobject_self_update(
    p_prev: np.ndarray,
    p_moving: np.ndarray,
    p_body_moving: float,
    p_touch: float,
    p_visual: np.ndarray,
    config: ProtoobjectConfig | None = None,
) -> np.ndarray:
    """Eq. 3 for every protoobject at once; arrays of shape (n,), returns the new P(self)."""
    cfg = config or ProtoobjectConfig()
    p_prev = np.asarray(p_prev, dtype=np.float64)
    om = np.asarray(p_moving, dtype=np.float64)
    beta = cfg.low_level_weight * (1.0 - p_touch)  # a pushed object moves with the arm in the field too
    prior = (1 - beta) * p_prev + beta * np.asarray(p_visual, float)

    def lik(p1_moving: float, p1_still: float) -> np.ndarray:
        # sum_b P(O_M | B_M=b, class) P(B_M=b), with O_M soft
        l_moving = om * p1_moving + (1 - om) * (1 - p1_moving)
        l_still = om * p1_still + (1 - om) * (1 - p1_still)
        return p_body_moving * l_moving + (1 - p_body_moving) * l_still

    l_self = lik(cfg.p_move_self_body_moving, cfg.p_move_self_body_still)
    l_out = lik(cfg.p_move_out_body_moving, cfg.p_move_out_body_still)
    a_self = (1 - p_touch) * l_self * prior + p_touch * prior
    a_out = (1 - p_touch) * l_out * (1 - prior) + p_touch * (1 - prior)
    post = a_self / (a_self + a_out)
    return post.clip(cfg.p_min, cfg.p_max)


def mean_under_labels(labels: np.ndarray, values: np.ndarray, n_labels: int) -> np.ndarray:
    """(n_labels,) mean of ``values`` over the pixels of each label of ``labels`` (0 where none)."""
    flat = labels.ravel()
    cnt = np.bincount(flat, minlength=n_labels)
    total = np.bincount(flat, weights=values.ravel(), minlength=n_labels)
    return total / np.maximum(cnt, 1)


class ProtoobjectSelf:
    """P(self) of the K working-memory slots, frame after frame (Eq. 3)."""

    def __init__(self, n_slots: int, config: ProtoobjectConfig | None = None) -> None:
        self.config = config or ProtoobjectConfig()
        self.n_slots = int(n_slots)
        self.reset()

    def reset(self) -> None:
        self.p = np.full(self.n_slots, self.config.prior)

    def start(self, new: np.ndarray, p_visual: np.ndarray) -> None:
        """Newly attended protoobjects start from the visual field under their mask (or the prior)."""
        cfg = self.config
        start = p_visual if cfg.start_from_visual_field else np.full_like(p_visual, cfg.prior)
        self.p[new] = start[new].clip(cfg.p_min, cfg.p_max)

    def update(
        self,
        seen: np.ndarray,
        valid: np.ndarray,
        p_moving: np.ndarray,
        p_body_moving: float,
        p_touch: float,
        p_visual: np.ndarray,
    ) -> np.ndarray:
        """Eq. 3 on the slots seen this frame; empty slots return to the prior. Returns P(self)."""
        upd = protoobject_self_update(self.p, p_moving, p_body_moving, p_touch, p_visual, self.config)
        self.p = np.where(seen, upd, self.p)
        self.p[~valid] = self.config.prior
        return self.p
