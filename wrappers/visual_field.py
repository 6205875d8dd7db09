"""Eqs. 6-8: the visual field, a velocity-aware self grid P(S) over 5x5-pixel nodes.

One node per ``decimation`` x ``decimation`` pixels carries P(S) and P(W_d) over five motion
hypotheses d = stay, up, down, left, right. docs/METHOD.md "Layer 1" fixes the Bayesian-occupancy form
of Eq. 7 (the velocity factor multiplies both branches):

    s_d = T_d P(S),  w_d = T_d P(W_d)
    a_self(d) = P_A(d) w_d ((1 - eps) s_d + eps (1 - s_d))
    a_out(d)  = P_A(d) w_d (eps s_d + (1 - eps) (1 - s_d))
    Z = sum_d L1 a_self(d) + L0 a_out(d)
    P(S) = sum_d L1 a_self(d) / Z                     (Eq. 6)
    P(W_d) = (L1 a_self(d) + L0 a_out(d)) / Z        (Eq. 8, normalised)

T_d moves the grid content one node towards d (fill 0.5 for P(S), uniform for P(W) at the border).
L_s = P(V_M, B_M | S = s) is marginalised over P(B_M) with a soft V_M in [0, 1]:

    L_s = sum_b P(B_M = b) [V_M l(1 | b, s) + (1 - V_M) l(0 | b, s)]

with the likelihood table ``l`` of ``VisualFieldConfig``; its B_M = 1 rows are the rates at which
arm nodes and other nodes showed motion evidence while the simulated arm moved (0.3 and 0.03 per
frame, measured against the renderer's segmentation on two scenes). Under B_M = 1 a still node is evidence
against self (so self belief leaves the arm's trail); under B_M = 0 a still node is no evidence
either way and a moving node is evidence for out. P(W) is mixed with the uniform distribution by a
small ``velocity_mixing`` before each prediction (P_A is applied every frame; without it P(W_stay)
decays to 0). Only the body moves self content, so with ``body_gated_motion`` the direction prior
is P_A(d | B_M) = r P(B_M) P_A(d) + (1 - r P(B_M)) [d = stay]: a still arm's self belief stays where
the arm is instead of flowing on along its last learned velocity, and a moving arm's belief moves by
one node only in the fraction r = ``motion_rate`` of frames that matches the arm's image speed
(about 1 pixel per frame against 5-pixel nodes; r = 1 is the paper's every-frame shift). Both are
declared choices. ``printed_form=True`` uses Eq. 7 exactly as printed (P(W_d) inside the epsilon branch).

Appearance evidence (``background_match``, a declared departure): Eqs. 6-8 see only motion, so where the
arm has just left, a still node under a moving arm is weak evidence against self (0.7 / 0.97 per frame)
and the arm leaves a trail of self belief about 13 frames long. Each node remembers the colour it showed
while it was out (P(S) under ``reference_below``, after the colour has held ``reference_frames`` frames,
so the inside of a passing arm, or an arm believed out for a moment, is not taken as background); a node
whose mean colour is within ``match_distance`` (CIE Lab) of its reference multiplies L1 by
``l_match_self`` and L0 by ``l_match_out``. A node that does not match is no evidence either way (an
object pushed to a new place does not look like what was there), so the cue can only say "this looks
like the background it was", never "this is the arm".

``NodeGrid`` is the node lattice over the image (pooling pixels to nodes, upsampling nodes to pixels,
node centres) that V_M, P(S) and the top-down prior (``top_down.py``) share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import cv2
import numpy as np

from .jit import kernel
from .validation import FLAG, PROBABILITY, Custom, Int, Real, Rule, is_real, validate

__all__ = ["VisualFieldConfig", "VisualField", "NodeGrid", "padded_shift_index"]

# direction index -> (row step, column step) the content moves by
_DIRS = ((0, 0), (-1, 0), (1, 0), (0, -1), (0, 1))


#: The likelihood fields of ``VisualFieldConfig``: l(V_M | B_M, S), each a probability in (0, 1].
LIKELIHOODS = tuple(
    f"l_{v}_body_{b}_{s}" for b in ("moving", "still") for v in ("move", "still") for s in ("self", "out")
)


def _direction_prior(value: object) -> bool:
    return (
        isinstance(value, (tuple, list))
        and len(value) == 5
        and all(is_real(p) and math.isfinite(p) and p > 0 for p in value)
        and abs(sum(value) - 1.0) <= 1e-6
    )


@dataclass(frozen=True)
class VisualFieldConfig:
    """Parameters of the visual-field grid filter (Eqs. 6-8)."""

    decimation: int = 5  # pixels per node side; paper Table II (5x5 pixels/node)
    p_a: tuple[float, float, float, float, float] = (0.1, 0.225, 0.225, 0.225, 0.225)  # P_A; Table II
    eps: float = 1e-4  # non-constant velocity epsilon; paper Table II
    l_move_body_moving_self: float = 0.3  # l(V=1 | B=1, S=1); measured rate on arm nodes, docs/METHOD.md "Left open"
    l_still_body_moving_self: float = 0.7  # l(V=0 | B=1, S=1); 1 - the above, idem
    l_move_body_moving_out: float = 0.03  # l(V=1 | B=1, S=0); measured rate off the arm, idem
    l_still_body_moving_out: float = 0.97  # l(V=0 | B=1, S=0); 1 - the above, idem
    l_move_body_still_self: float = 0.05  # l(V=1 | B=0, S=1); chosen, idem
    l_still_body_still_self: float = 0.9  # l(V=0 | B=0, S=1); chosen, idem (equal to out's: no evidence)
    l_move_body_still_out: float = 0.08  # l(V=1 | B=0, S=0); chosen (mildly out), idem
    l_still_body_still_out: float = 0.9  # l(V=0 | B=0, S=0); chosen, idem
    velocity_mixing: float = 0.1  # P(W) <- (1-m) P(W) + m/5 before predicting; chosen, module docstring
    body_gated_motion: bool = True  # P_A(d | B_M): still body, still self; chosen, module docstring
    motion_rate: float = 0.2  # r: node shifts per frame of a moving arm (~1 px/frame / 5 px); chosen, idem
    p_min: float = 0.01  # lower clamp of P(S); chosen (keeps nodes responsive)
    p_max: float = 0.99  # upper clamp of P(S); chosen, idem
    printed_form: bool = False  # True: Eq. 7 exactly as printed; docs/METHOD.md "Layer 1" (flag only)
    background_match: bool = True  # appearance evidence: a node that looks as it did when out; docs/METHOD.md "Layer 1"
    l_match_self: float = 0.2  # l(match | S=1); chosen
    l_match_out: float = 0.9  # l(match | S=0); chosen
    match_distance: float = 8.0  # CIE Lab distance under which a node matches its reference; chosen
    reference_below: float = 0.1  # a node's colour is its reference while P(S) is under this; chosen
    reference_frames: int = 30  # ... and after it has held (within match_distance) this many frames; chosen

    RULES: ClassVar[dict[str, Rule]] = {
        "decimation": Int(1, 1024),
        "p_a": Custom(_direction_prior, "5 positive finite numbers summing to 1"),
        "eps": Real(0.0, 0.5, lo_open=True, hi_open=True),
        **{name: Real(0.0, 1.0, lo_open=True) for name in LIKELIHOODS},
        "velocity_mixing": PROBABILITY,
        "body_gated_motion": FLAG,
        "motion_rate": Real(0.0, 1.0, lo_open=True),
        "p_min": PROBABILITY,
        "p_max": PROBABILITY,
        "printed_form": FLAG,
        "background_match": FLAG,
        "l_match_self": Real(0.0, 1.0, lo_open=True),
        "l_match_out": Real(0.0, 1.0, lo_open=True),
        "match_distance": Real(0.0, 400.0, lo_open=True),
        "reference_below": PROBABILITY,
        "reference_frames": Int(0, 100000),
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("p_min", "p_max", False),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


def padded_shift_index(shape: tuple[int, int], dirs: tuple[tuple[int, int], ...] = _DIRS) -> np.ndarray:
    """Flat indices (len(dirs), Gh, Gw) into a grid padded by one node on each side, (Gh + 2, Gw + 2):
    ``padded.ravel()[idx[i]]`` equals ``shift(grid, *dirs[i], fill)`` when the padding holds ``fill``
    and the interior holds ``grid`` (moves of at most one node). One ``take`` makes all the moves."""
    h, w = shape
    if any(abs(dr) > 1 or abs(dc) > 1 for dr, dc in dirs):
        raise ValueError(f"padded_shift_index moves by at most one node, got {dirs}")
    rows, cols = np.mgrid[0:h, 0:w]
    return np.stack([(rows - dr + 1) * (w + 2) + (cols - dc + 1) for dr, dc in dirs])


def _sq_dist(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Squared distance per pixel of two (h, w, 3) colour images: ``((a - b) ** 2).sum(axis=2)``, the
    channels summed in np.sum's order without its slow reduction over a 3-long axis."""
    sq = a - b
    sq *= sq
    return sq[..., 0] + sq[..., 1] + sq[..., 2]


class VisualField:
    """The self grid of Eqs. 6-8 over a (Gh, Gw) node lattice."""

    def __init__(self, grid_shape: tuple[int, int], config: VisualFieldConfig | None = None) -> None:
        self.config = config or VisualFieldConfig()
        self.grid_shape = (int(grid_shape[0]), int(grid_shape[1]))
        c = self.config
        self._p_a = np.asarray(c.p_a, dtype=np.float64)[:, None, None]
        self._stay = np.array([1.0, 0.0, 0.0, 0.0, 0.0])[:, None, None]
        # l[b, v, s] likelihood table
        self._l = np.array(
            [
                [
                    [c.l_still_body_still_out, c.l_still_body_still_self],
                    [c.l_move_body_still_out, c.l_move_body_still_self],
                ],
                [
                    [c.l_still_body_moving_out, c.l_still_body_moving_self],
                    [c.l_move_body_moving_out, c.l_move_body_moving_self],
                ],
            ]
        )
        self.reset()

    def reset(self) -> None:
        self.p_self = np.full(self.grid_shape, 0.5)
        self.p_w = np.full((5, *self.grid_shape), 0.2)
        self.reference = np.zeros((*self.grid_shape, 3), dtype=np.float32)  # Lab of each node when out
        self.has_reference = np.zeros(self.grid_shape, dtype=bool)
        self.candidate = np.zeros((*self.grid_shape, 3), dtype=np.float32)  # the colour each node holds
        self.held = np.zeros(self.grid_shape, dtype=np.int64)  # frames it has held it

    def likelihoods(self, v_m: np.ndarray, p_body_moving: float) -> tuple[np.ndarray, np.ndarray]:
        """L0, L1 = P(V_M, B_M | S = 0 / 1) per node, marginalised over P(B_M) and the soft V_M."""
        v = np.asarray(v_m, dtype=np.float64).clip(0.0, 1.0)
        pb = float(p_body_moving)
        lik = self._l
        lb = (1 - pb) * lik[0] + pb * lik[1]  # (v, s)
        still = 1 - v
        l0 = still * lb[0, 0] + v * lb[1, 0]
        l1 = still * lb[0, 1] + v * lb[1, 1]
        return l0, l1

    def update(self, v_m: np.ndarray, p_body_moving: float, colour: np.ndarray | None = None) -> np.ndarray:
        """One step of Eqs. 6-8 with per-node motion evidence ``v_m`` (Gh, Gw) in [0, 1] and, with
        ``background_match``, each node's mean colour ``colour`` (Gh, Gw, 3) in CIE Lab."""
        c = self.config
        l0, l1 = self.likelihoods(v_m, p_body_moving)
        if l0.shape != self.grid_shape:
            raise ValueError(f"VisualField.update expected v_m of shape {self.grid_shape}, got {l0.shape}")
        if not c.background_match:
            colour = None
        if colour is not None:
            if colour.shape != (*self.grid_shape, 3):
                raise ValueError(
                    f"VisualField.update expected colour of shape {(*self.grid_shape, 3)}, got {colour.shape}"
                )
            dist2 = _sq_dist(colour, self.reference)
            match = self.has_reference & (dist2 < c.match_distance**2)
            l1 = np.where(match, l1 * c.l_match_self, l1)
            l0 = np.where(match, l0 * c.l_match_out, l0)
        p_a = self._p_a[:, 0, 0]
        if c.body_gated_motion:
            g = c.motion_rate * float(p_body_moving)
            p_a = g * p_a + (1.0 - g) * self._stay[:, 0, 0]
        self.p_self, self.p_w = _field_step(
            self.p_self, self.p_w, l0, l1, p_a, c.eps, c.velocity_mixing, c.p_min, c.p_max, c.printed_form
        )
        if colour is not None:
            same = _sq_dist(colour, self.candidate) < c.match_distance**2
            self.held = np.where(same, self.held + 1, 0)
            np.copyto(self.candidate, colour, where=~same[..., None])  # (boolean-index assignment is slower)
            out = (self.p_self < c.reference_below) & (self.held >= c.reference_frames)
            np.copyto(self.reference, colour, where=out[..., None])
            self.has_reference |= out
        return self.p_self


@kernel
def _field_step(
    p_self: np.ndarray,
    p_w: np.ndarray,
    l0: np.ndarray,
    l1: np.ndarray,
    p_a: np.ndarray,
    eps: float,
    mixing: float,
    p_min: float,
    p_max: float,
    printed: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. 6-8 on every node: P(W) mixed with the uniform distribution (``mixing``), each hypothesis d
    predicted from the neighbour it moves from (``_DIRS``; 0.5 for P(S) and 0.2 for P(W) beyond the
    border), weighed by L0 / L1 and normalised; returns the new (P(S) clipped, P(W_d)). The numbers of the
    array expressions in the module docstring, the five hypotheses summed in order."""
    h, w = p_self.shape
    keep = 1.0 - mixing
    share = mixing / 5.0
    not_eps = 1.0 - eps
    new_s = np.empty((h, w))
    new_w = np.empty((5, h, w))
    joint = np.empty(5)
    for r in range(h):
        for q in range(w):
            z = 0.0
            a_sum = 0.0
            for d in range(5):
                rr, qq = r - _DR[d], q - _DC[d]
                inside = 0 <= rr < h and 0 <= qq < w
                s_d = p_self[rr, qq] if inside else 0.5
                w_d = keep * p_w[d, rr, qq] + share if inside else 0.2
                if printed:
                    ws = w_d * s_d
                    a_self = not_eps * p_a[d] * ws + eps * p_a[d] * (1 - ws)
                    a_out = eps * p_a[d] * ws + not_eps * p_a[d] * (1 - ws)
                else:
                    pa_w = p_a[d] * w_d
                    not_s = 1 - s_d
                    a_self = pa_w * (not_eps * s_d + eps * not_s)
                    a_out = pa_w * (eps * s_d + not_eps * not_s)
                joint[d] = l1[r, q] * a_self + l0[r, q] * a_out
                z = joint[d] if d == 0 else z + joint[d]
                a_sum = a_self if d == 0 else a_sum + a_self
            new_s[r, q] = min(max(l1[r, q] * a_sum / z, p_min), p_max)
            total = 0.0
            for d in range(5):
                new_w[d, r, q] = joint[d] / z
                total = new_w[d, r, q] if d == 0 else total + new_w[d, r, q]
            if printed:  # Eq. 8 as printed is not a distribution over d; normalise it
                for d in range(5):
                    new_w[d, r, q] = new_w[d, r, q] / total
    return new_s, new_w


_DR = np.array([dr for dr, _ in _DIRS])
_DC = np.array([dc for _, dc in _DIRS])


class NodeGrid:
    """The node lattice of the visual field over an (H, W) image, ``decimation`` pixels per node side
    (the last row / column of nodes may reach past the image)."""

    def __init__(self, image_shape: tuple[int, int], decimation: int) -> None:
        self.h, self.w = int(image_shape[0]), int(image_shape[1])
        self.decimation = d = int(decimation)
        self.shape = (-(-self.h // d), -(-self.w // d))

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) pixel coordinates of every node centre, two (Gh, Gw) float64 arrays."""
        d = self.decimation
        vv, uu = np.mgrid[0 : self.shape[0], 0 : self.shape[1]].astype(np.float64)
        return (uu + 0.5) * d, (vv + 0.5) * d

    def pool(self, pix: np.ndarray) -> np.ndarray:
        """Area-average a pixel map (any resolution of the image) to the nodes, float64 (Gh, Gw)."""
        gh, gw = self.shape
        pooled = cv2.resize(pix.astype(np.float32, copy=False), (gw, gh), interpolation=cv2.INTER_AREA)
        return pooled.astype(np.float64)

    def upsample(self, grid: np.ndarray, size: tuple[int, int]) -> np.ndarray:
        """Bilinear float32 map of a node grid at ``size`` = (rows, cols), the image or a scaled copy."""
        d = self.decimation
        gh, gw = self.shape
        h, w = size
        up = cv2.resize(
            grid.astype(np.float32),
            (round(gw * d * w / self.w), round(gh * d * h / self.h)),
            interpolation=cv2.INTER_LINEAR,
        )
        return up[:h, :w]
