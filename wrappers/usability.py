"""Eq. 5 and Table II: object use, the recursive P(usable) per protoobject and its gate.

docs/METHOD.md "Layer 3" fixes the reading:

    P(U_k) ∝ P(O_M | B_M, T, U) * sum_s P(S = s | U) P(S = s | B_M, T, O_M) * P(U_{k-1})

The eight-entry rows of Table II are indexed with O_M slowest and (B_M, T) = 00, 01, 10, 11 inside
each half; ``TABLE_II`` below spells that out entry by entry. The binary cues are uncertain, so the
likelihood is marginalised over P(B_M), P(T), P(O_M) and the low-level P(S) (soft evidence):

    L(U) = sum_{b,t,o,s} P(b) P(t) P(o) P(s) * P(O_M = o | b, t, U) * P(S = s | U, t)

Two declared choices (docs/METHOD.md "Left open"), each behind a flag so the printed form stays available:

* ``s_term_needs_touch``: P(S | U) of Table II is applied in the touching branch (t = 1) only; under
  t = 0 it is uniform. Applied every frame, its 0.53 / 0.47 asymmetry multiplies the odds of every
  confident outbody region by 1.06 per frame, so after a few seconds every outbody region (fixed
  objects and stickers included) would pass 0.5 without ever being touched.
* ``self_motion_is_body``: under s = 1 the protoobject's motion is the arm's own, so P(O_M | ..) is
  the self motion model of Eq. 3, P(O_M | B_M, S = 1), the same for both U (the object-moves cue of
  Table II is about outbody motion). Then a self protoobject moving with the touching arm gains no
  usability, and the 0.47 / 0.5 of P(S | U) makes its P(U) fall, as in the paper's Fig. 3.

The posterior is clamped to [p_min, p_max] so it stays responsive, and a protoobject is updated
only once it has been tracked for ``min_age`` frames and has been seen still while the arm moved
(untouched) for ``min_outbody_frames`` frames: usability is inferred for regions discerned as
outbody by their own cue (section V-B), so an arm part, which moves whenever the arm does, is not
read as a pushed object even when its self belief is poor. Conversely a protoobject seen moving while
the arm moved and touched nothing has moved *with the arm*: that is the self cue of Eq. 3 (Table II
gives it no weight for U), and in a region that is also seen still while the arm moves it is an arm
fragment merged with a still object (same colour), not an object the arm pushes. Each protoobject keeps
the score m <- ``self_motion_decay`` * m + P(O_M) P(B_M) (1 - P(T)); while m exceeds
``self_motion_veto`` its P(U) is not raised (``usability_gate``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .validation import FLAG, FRAMES, OPEN_PROBABILITY, PROBABILITY, Real, Rule, validate

__all__ = [
    "UsabilityConfig",
    "TABLE_II",
    "table_ii",
    "usability_tensor",
    "usability_update",
    "usability_gate",
    "UsabilityGate",
    "Usability",
]

P_U = 1.0 / 8.0  # Table II "uniform", P_u
P_O = 0.15  # Table II "outbody mov", P_o

#: Table II as docs/METHOD.md gives it: (B_M, T, O_M) -> (P(O_M | B_M, T, U=1), P(O_M | B_M, T, U=0)).
TABLE_II: dict[tuple[int, int, int], tuple[float, float]] = {
    (0, 0, 0): (P_U, P_U),
    (0, 1, 0): (0.08, P_U),
    (1, 0, 0): (P_U, P_U),
    (1, 1, 0): (P_O, 1 - P_O),
    (0, 0, 1): (P_U, P_U),
    (0, 1, 1): (P_U, P_U),
    (1, 0, 1): (P_U, P_U),
    (1, 1, 1): (1 - P_O, P_O),
}

#: Table II "self being usable": P(S = s | U = u) as [u][s]; U=0 -> (0.5, 0.5), U=1 -> (0.53, 0.47).
P_S_GIVEN_U = np.array([[0.5, 0.5], [0.53, 0.47]])


@dataclass(frozen=True)
class UsabilityConfig:
    """Parameters of the usability layer (Eq. 5)."""

    prior: float = 0.1  # P(U_0) of a newly attended protoobject; chosen, see docs/METHOD.md "Left open"
    p_min: float = 0.05  # lower clamp of P(U); chosen (keeps a push discoverable within 2-3 frames)
    min_outbody_frames: int = 5  # frames it was still while the arm moved, untouched; chosen, docstring
    min_age: int = 30  # frames (1 s) a protoobject is tracked before its usability is updated; chosen
    p_max: float = 0.99  # upper clamp of P(U); chosen, idem
    self_motion_decay: float = 0.99  # per-frame decay of the moved-with-the-untouched-arm score; chosen, docstring
    self_motion_veto: float = 1.0  # score above which a protoobject gains no usability; chosen, docstring
    s_term_needs_touch: bool = True  # P(S|U) only in the touching branch; chosen, module docstring
    self_motion_is_body: bool = True  # object motion uninformative when s = 1; chosen, module docstring
    known_self_share: float = 0.25  # a discovered slot (P(U) > 0.5) near the arm is armlike only when more than
    # this share of its mask is believed self (top-down), not for lying in the chain's band (1: off); chosen idem
    hold_armlike: bool = True  # an armlike slot's P(U) is set aside, not lost, and given back when it is clear
    # of the arm again (False: it restarts from the prior); chosen on proc-val and the paper scenes (`update`)

    RULES: ClassVar[dict[str, Rule]] = {
        "prior": OPEN_PROBABILITY,
        "p_min": OPEN_PROBABILITY,
        "min_outbody_frames": FRAMES,
        "min_age": FRAMES,
        "p_max": OPEN_PROBABILITY,
        "self_motion_decay": PROBABILITY,
        "self_motion_veto": Real(0.0, math.inf),
        "s_term_needs_touch": FLAG,
        "self_motion_is_body": FLAG,
        "known_self_share": PROBABILITY,
        "hold_armlike": FLAG,
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("p_min", "prior", False),
        ("prior", "p_max", False),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


def table_ii(b_m: int, t: int, o_m: int, u: int) -> float:
    """P(O_M = o_m | B_M = b_m, T = t, U = u) from Table II (docs/METHOD.md's index order)."""
    usable, not_usable = TABLE_II[(int(b_m), int(t), int(o_m))]
    return usable if u else not_usable


def usability_tensor(
    config: UsabilityConfig | None = None, self_motion: tuple[float, float] = (0.05, 0.8)
) -> np.ndarray:
    """Likelihood tensor K[u, b, t, o, s] = P(O_M = o | b, t, u[, s]) * P(S = s | u[, t]).

    ``self_motion`` = (P(O_M=1 | B_M=0, S=1), P(O_M=1 | B_M=1, S=1)), the self motion model of Eq. 3
    used under s = 1 when ``config.self_motion_is_body``."""
    cfg = config or UsabilityConfig()
    k = np.zeros((2, 2, 2, 2, 2))
    for u in range(2):
        for b in range(2):
            for t in range(2):
                for o in range(2):
                    for s in range(2):
                        p_o = table_ii(b, t, o, u)
                        if cfg.self_motion_is_body and s == 1:
                            p_o = self_motion[b] if o == 1 else 1.0 - self_motion[b]
                        p_s = P_S_GIVEN_U[u, s] if (t == 1 or not cfg.s_term_needs_touch) else 0.5
                        k[u, b, t, o, s] = p_o * p_s
    return k


def _pair(p: np.ndarray) -> np.ndarray:
    """(..., 2) float64 [1 - p, p]: ``np.stack([1 - p, p], axis=-1)`` without np.stack's Python-level cost."""
    out = np.empty(p.shape + (2,))
    out[..., 0] = 1 - p
    out[..., 1] = p
    return out


def usability_update(
    p_prev: np.ndarray,
    p_body_moving: float,
    p_touch: float,
    p_moving: np.ndarray,
    p_self: np.ndarray,
    tensor: np.ndarray,
    config: UsabilityConfig | None = None,
) -> np.ndarray:
    """One recursive step of Eq. 5 for every protoobject at once (arrays of shape (n,))."""
    cfg = config or UsabilityConfig()
    p_prev = np.asarray(p_prev, dtype=np.float64)
    pb = np.array([1 - p_body_moving, p_body_moving])
    pt = np.array([1 - p_touch, p_touch])
    po = _pair(np.asarray(p_moving, float))  # (n, 2)
    ps = _pair(np.asarray(p_self, float))  # (n, 2)
    k_bt = np.einsum("ubtos,b,t->uos", tensor, pb, pt)
    lik = np.einsum("uos,no,ns->nu", k_bt, po, ps)  # (n, 2): L(U=0), L(U=1)
    num = lik[:, 1] * p_prev
    den = num + lik[:, 0] * (1 - p_prev)
    post = np.where(den > 0, num / np.where(den > 0, den, 1.0), p_prev)
    return post.clip(cfg.p_min, cfg.p_max)


def usability_gate(
    p_prev: np.ndarray,
    p_new: np.ndarray,
    age: np.ndarray,
    outbody_frames: np.ndarray,
    self_motion: np.ndarray,
    config: UsabilityConfig | None = None,
) -> np.ndarray:
    """Which Eq. 5 updates a protoobject takes (arrays of shape (n,)), as the module docstring says.

    Returns the gated P(U): ``p_new`` for protoobjects tracked for at least ``min_age`` frames and seen
    still while the arm moved untouched for at least ``min_outbody_frames`` frames, except that a
    protoobject whose moved-with-the-untouched-arm score ``self_motion`` exceeds ``self_motion_veto``
    only takes decreases; ``p_prev`` otherwise."""
    cfg = config or UsabilityConfig()
    p_prev = np.asarray(p_prev, dtype=np.float64)
    p_new = np.asarray(p_new, dtype=np.float64)
    ready = (np.asarray(age) >= cfg.min_age) & (np.asarray(outbody_frames) >= cfg.min_outbody_frames)
    vetoed = np.asarray(self_motion, dtype=np.float64) > cfg.self_motion_veto
    gated = np.where(vetoed, np.minimum(p_new, p_prev), p_new)
    return np.where(ready, gated, p_prev)


class UsabilityGate:
    """The per-slot state ``usability_gate`` reads: frames each protoobject was seen still while the
    arm moved untouched (its own outbody cue), and its moved-with-the-untouched-arm score."""

    def __init__(self, n_slots: int, config: UsabilityConfig | None = None) -> None:
        self.config = config or UsabilityConfig()
        self.n_slots = int(n_slots)
        self.reset()

    def reset(self) -> None:
        self.outbody_frames = np.zeros(self.n_slots, dtype=np.int64)
        self.self_motion = np.zeros(self.n_slots)

    def restart(self, fresh: np.ndarray) -> None:
        """Slots with a new protoobject, or none, start from zero."""
        self.outbody_frames[fresh] = 0
        self.self_motion[fresh] = 0.0

    def observe(self, seen: np.ndarray, p_moving: np.ndarray, p_body_moving: float, p_touch: float) -> None:
        """Count a still (untouched) frame of a moving arm; accumulate motion with the untouched arm."""
        quiet = seen & (p_moving < 0.5) & (p_body_moving > 0.5) & (p_touch < 0.5)
        self.outbody_frames += quiet
        # moved with the arm while it touched nothing: the self cue of Eq. 3, not a push
        with_arm = np.where(seen, p_moving, 0.0) * p_body_moving * (1.0 - p_touch)
        self.self_motion = self.config.self_motion_decay * self.self_motion + with_arm

    def __call__(self, p_prev: np.ndarray, p_new: np.ndarray, age: np.ndarray) -> np.ndarray:
        return usability_gate(p_prev, p_new, age, self.outbody_frames, self.self_motion, self.config)


class Usability:
    """P(usable) of the K working-memory slots, frame after frame (Eq. 5 and its gate)."""

    def __init__(
        self, n_slots: int, config: UsabilityConfig | None = None, self_motion: tuple[float, float] = (0.05, 0.8)
    ) -> None:
        self.config = config or UsabilityConfig()
        self.n_slots = int(n_slots)
        self.tensor = usability_tensor(self.config, self_motion)
        self.gate = UsabilityGate(n_slots, self.config)
        self.reset()

    def reset(self) -> None:
        self.p = np.full(self.n_slots, self.config.prior)
        self.aside = np.full(self.n_slots, np.nan)  # the P(U) an armlike slot had (NaN: none set aside)
        self.gate.reset()

    @property
    def belief(self) -> np.ndarray:
        """(K,) what each slot has learned: its P(U), or the P(U) set aside while it is armlike."""
        return np.where(np.isnan(self.aside), self.p, self.aside)

    def start(self, new: np.ndarray) -> None:
        """Newly attended protoobjects start from the prior."""
        self.p[new] = self.config.prior
        self.aside[new] = np.nan

    def update(
        self,
        seen: np.ndarray,
        valid: np.ndarray,
        new: np.ndarray,
        age: np.ndarray,
        p_moving: np.ndarray,
        p_self: np.ndarray,
        p_body_moving: float,
        p_touch: float,
        recalled: list[tuple[int, int, float]],
        readings: np.ndarray | None = None,
        on_arm: np.ndarray | None = None,
        free: np.ndarray | None = None,
        on_self: np.ndarray | None = None,
    ) -> np.ndarray:
        """Eq. 5 on the slots seen this frame; empty slots return to the prior. Returns P(usable).

        Without ``readings`` (the paper's reading) the cues are this frame's B_M, T and O_M, through the
        gate; ``recalled`` = (slot, outbody frames, self-motion score) of re-identified protoobjects,
        whose gate state comes back. With ``readings`` (K,) from interaction.py (1 displaced, 0 stayed,
        -1 none) a slot with a reading takes Eq. 5 with (B_M = 1, T = 1, O_M = reading): the contact's
        outcome; the others keep their P(U), except that a slot believed self (P(self) > 0.5) or lying
        mostly in the arm region (``on_arm`` (K,), its share there, > 0.5) is held at the prior; ``free``
        (K,) marks slots seen moving on their own clear of the arm's kinematic chain after a contact, which
        are outbody in Eq. 5 and in the first test whatever their P(self). With ``hold_armlike`` the P(U)
        a slot had when it became armlike is set aside (`belief`) and given back the first frame it is
        seen clear of the arm again: the arm passing over or resting beside a discovered object hides
        what was learned of it while the two cannot be told apart, and does not erase it. ``on_self``
        (K,): each mask's share where the robot believes itself (top-down P(self), without the chain's
        band); a discovered slot (P(U) or what is set aside > 0.5) lying in the band is armlike only when
        that share exceeds ``known_self_share``: beside the arm it is the object, merged with the hand not."""
        cfg = self.config
        self.gate.restart(new | ~valid)
        for i, out, sm in recalled:
            self.gate.outbody_frames[i], self.gate.self_motion[i] = out, sm
        self.gate.observe(seen, p_moving, p_body_moving, p_touch)
        if readings is None:
            upd = usability_update(self.p, p_body_moving, p_touch, p_moving, p_self, self.tensor, cfg)
            self.p = np.where(seen, self.gate(self.p, upd, age), self.p)
        else:
            read = seen & (np.asarray(readings) >= 0)
            # what moves on its own clear of the arm's chain is outbody, whatever the visual field says
            outbody = np.zeros(len(self.p), dtype=bool) if free is None else np.asarray(free, dtype=bool)
            # use is a property of outbody protoobjects: a slot believed to be the arm, or lying mostly where
            # the arm is (it merged with it), holds no usable object
            armlike = (np.asarray(p_self) > 0.5) & ~outbody
            if on_arm is not None:
                near = np.asarray(on_arm) > 0.5
                if on_self is not None and cfg.known_self_share < 1.0:
                    # a discovered slot beside the arm is the object, unless its mask holds what the robot
                    # believes itself (the hand merged with it)
                    near &= ~((self.belief > 0.5) & (np.asarray(on_self) <= cfg.known_self_share))
                armlike |= near
            hidden = seen & armlike
            if cfg.hold_armlike:  # clear of the arm again: what was set aside comes back
                clear = seen & ~armlike & ~np.isnan(self.aside)
                self.p = np.where(clear, self.aside, self.p)
                self.aside[clear] = np.nan
            p_s = np.where(outbody, 0.0, p_self)
            upd = usability_update(self.p, 1.0, 1.0, np.where(read, readings, 0.0), p_s, self.tensor, cfg)
            self.p = np.where(read, upd, self.p)
            if cfg.hold_armlike:
                aside = hidden & np.isnan(self.aside)
                self.aside[aside] = self.p[aside]
            self.p = np.where(hidden, cfg.prior, self.p)
        self.p[~valid] = cfg.prior
        self.aside[~valid] = np.nan
        return self.p
