"""Beyond the paper: the intrinsic reward, from the perception beliefs only (never from ground truth).

Notation: H(p) = -p log2 p - (1-p) log2 (1-p), the binary entropy in bits; P_k(U_j) the usability
belief (Eq. 5) of the protoobject with id j at frame k; P_k(S_n) the self belief of visual-field node n.

The paper's terms (each weighted and switchable in ``RewardConfig``):

* ``self_info``: information gain of the self map, the drop of its mean node entropy,
  r = mean_n H(P_{k-1}(S_n)) - mean_n H(P_k(S_n)) (visual-field map, without top-down).
* ``usable_info``: information gain of the usability beliefs, summed over protoobjects that keep their
  id from one frame to the next, r = sum_j H(P_{k-1}(U_j)) - H(P_k(U_j)).
* ``certain_bonus``: a one-time bonus each time a protoobject id's P(usable) first crosses one of
  ``certain_thresholds`` upwards, r = sum over crossings of 1 (once per id and threshold).
* ``touch_novelty``: on each touch onset (P(T) rising through 0.5), r = 1 / sqrt(1 + n) with n the
  onsets so far in the episode, so that touching is rewarding but repeated touching less so.

New knowledge only (off in the wrapper's defaults; ``selfdisc train --reward-terms new_knowledge``;
its default was this term until 0.4, now only ``certain_bonus`` at 1/2 and ``push_novelty``):

* ``new_knowledge``: what a protoobject is now known to be usable beyond the best it was ever known,

      K_k(j) = 1 - H(P_k(U_j))   if P_k(U_j) > 1/2,   else 0      (bits known: "j is usable")
      R_k(j) = max_{t <= k} K_t(j)                                (the record of id j; R_{-1}(j) = 0)
      r_k    = sum_j max(0, K_k(j) - R_{k-1}(j))

  so one id pays at most max K (1 - H(p_max) bits) over a whole episode, however often it is pushed:
  repeating a known push earns nothing, and neither does P(usable) climbing back after Eq. 5's
  global touch cue lowered it while the hand pushed something else. Only the "usable" side counts:
  a new protoobject starts at the prior P(U_0) = 0.1 (already 0.53 bits "not usable"), and every
  still protoobject loses P(usable) during any push, so certainty about "not usable" is free.
  Its catch: K is ~0 when P(usable) crosses 1/2 and grows above it, so almost all it pays is
  certainty gained *after* the discovery; PPO learned to push discovered objects for it
  (docs/TRAINING.md, version 0.5).

and, computed where the decisions are known (the training env, `PushNovelty` below, because the
perception does not see what the policy chose):

* ``push_novelty``: a count-based novelty over protoobject ids, paid when a decision pushes the
  protoobject j in its slot (an empty slot or a sweep pays nothing),

      r = 1 / sqrt(1 + n(j))  if P(U_j) <= 1/2 at the decision, else 0
                                  n(j): the episode's earlier pushes of id j

  A push of what is already believed usable teaches nothing new about what is usable, so it pays
  nothing (0.4 paid it, and PPO learned to push discovered objects: docs/TRAINING.md).

The intrinsic reward is r = sum_term weight_term * r_term over the enabled terms. With
``clip_negative`` the information terms count only gains (entropy drops), not losses.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .validation import FINITE, FLAG, Custom, Rule, is_real, validate

__all__ = ["RewardConfig", "IntrinsicReward", "PushNovelty", "binary_entropy", "usable_knowledge"]


def _thresholds(value: object) -> bool:
    return isinstance(value, (tuple, list)) and all(is_real(t) and 0 < t < 1 for t in value)


@dataclass(frozen=True)
class RewardConfig:
    """Weights and switches of the intrinsic reward terms."""

    use_self_info: bool = True  # switch of the self-map information gain; chosen
    w_self_info: float = 10.0  # weight of the self-map information gain (bits per node); chosen
    use_usable_info: bool = True  # switch of the usability information gain; chosen
    w_usable_info: float = 1.0  # weight of the usability information gain (bits); chosen
    use_certain_bonus: bool = True  # switch of the usability-certain bonus; chosen
    w_certain_bonus: float = 1.0  # weight of each threshold crossing; chosen
    certain_thresholds: tuple[float, ...] = (0.5, 0.9)  # P(usable) levels that pay once per id; chosen
    use_touch_novelty: bool = False  # switch of the touch-onset novelty term; chosen (off by default)
    w_touch_novelty: float = 0.1  # weight of the touch-onset term; chosen
    use_new_knowledge: bool = False  # switch of the record gain of "usable" knowledge; off: the paper's terms
    w_new_knowledge: float = 1.0  # weight of the record gain (bits); chosen
    clip_negative: bool = True  # count entropy drops only; chosen

    RULES: ClassVar[dict[str, Rule]] = {
        "use_self_info": FLAG,
        "w_self_info": FINITE,
        "use_usable_info": FLAG,
        "w_usable_info": FINITE,
        "use_certain_bonus": FLAG,
        "w_certain_bonus": FINITE,
        "certain_thresholds": Custom(_thresholds, "a tuple of numbers in (0, 1)"),
        "use_touch_novelty": FLAG,
        "w_touch_novelty": FINITE,
        "use_new_knowledge": FLAG,
        "w_new_knowledge": FINITE,
        "clip_negative": FLAG,
    }

    def __post_init__(self) -> None:
        validate(self, self.RULES)


def binary_entropy(p: np.ndarray | float) -> np.ndarray:
    """H(p) in bits, elementwise."""
    p = np.clip(np.asarray(p, dtype=np.float64), 1e-12, 1 - 1e-12)
    return -(p * np.log2(p) + (1 - p) * np.log2(1 - p))


def usable_knowledge(p: np.ndarray | float) -> np.ndarray:
    """K(p) = 1 - H(p) for p > 1/2, else 0: the bits known that a protoobject is usable, elementwise."""
    p = np.asarray(p, dtype=np.float64)
    return np.where(p > 0.5, 1.0 - binary_entropy(p), 0.0)


class PushNovelty:
    """The ``push_novelty`` term: 1 / sqrt(1 + n(j)) for a push of protoobject id j pushed n(j) times before.

    The counts are per episode (`reset`); ``__call__(j, usable)`` records the push and returns its term:
    0 for ``j < 0`` (an empty slot, a sweep) and for a protoobject already believed usable (``usable``:
    its P(usable) > 1/2 when the decision was taken).
    """

    def __init__(self) -> None:
        self.counts: dict[int, int] = {}

    def reset(self) -> None:
        self.counts = {}

    def __call__(self, protoobject_id: int, usable: bool = False) -> float:
        j = int(protoobject_id)
        if j < 0:
            return 0.0
        n = self.counts.get(j, 0)
        self.counts[j] = n + 1
        return 0.0 if usable else float(1.0 / np.sqrt(1.0 + n))


class IntrinsicReward:
    """Stateful per-episode computation of the intrinsic reward terms."""

    TERMS = ("self_info", "usable_info", "certain_bonus", "touch_novelty", "new_knowledge")

    def __init__(self, config: RewardConfig | None = None) -> None:
        self.config = config or RewardConfig()
        self.reset()

    def reset(self) -> None:
        self._prev_self_h: float | None = None
        self._prev_usable: dict[int, float] = {}
        self._paid: set[tuple[int, float]] = set()
        self._record: dict[int, float] = {}
        self._prev_touch = 0.0
        self._touch_onsets = 0

    def __call__(
        self, self_map: np.ndarray, ids: np.ndarray, p_usable: np.ndarray, p_touch: float
    ) -> tuple[float, dict[str, float]]:
        """Return (weighted total, raw terms) for this frame; the first frame of an episode pays 0."""
        c = self.config
        terms = dict.fromkeys(self.TERMS, 0.0)
        h_self = float(binary_entropy(self_map).mean())
        if self._prev_self_h is not None:
            terms["self_info"] = self._prev_self_h - h_self
        self._prev_self_h = h_self
        ids_l = [int(i) for i in np.asarray(ids).reshape(-1)]
        pu = np.asarray(p_usable, dtype=np.float64).reshape(-1)
        gain = 0.0
        current: dict[int, float] = {}
        known = usable_knowledge(pu) if pu.size else pu
        for i, p, k in zip(ids_l, pu, known, strict=True):
            current[i] = float(p)
            best = self._record.get(i, 0.0)
            if k > best:
                terms["new_knowledge"] += float(k - best)
                self._record[i] = float(k)
            if i in self._prev_usable:
                d = float(binary_entropy(self._prev_usable[i]) - binary_entropy(p))
                gain += max(d, 0.0) if c.clip_negative else d
            for t in c.certain_thresholds:
                if p > t and (i, t) not in self._paid:
                    self._paid.add((i, t))
                    terms["certain_bonus"] += 1.0
        terms["usable_info"] = gain
        self._prev_usable = current
        if p_touch > 0.5 >= self._prev_touch:
            terms["touch_novelty"] = 1.0 / np.sqrt(1.0 + self._touch_onsets)
            self._touch_onsets += 1
        self._prev_touch = float(p_touch)
        if c.clip_negative:
            terms["self_info"] = max(terms["self_info"], 0.0)
        total = 0.0
        for name in self.TERMS:
            if getattr(c, f"use_{name}"):
                total += getattr(c, f"w_{name}") * terms[name]
        return float(total), terms
