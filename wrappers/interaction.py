"""Eq. 5, its O_M: interactive perception, did a protoobject's own place change across a contact.

Eq. 5 reads object use from three cues: the arm moves (B_M), the arm touches (T) and the protoobject
moves (O_M). Read frame by frame *during* the contact, O_M fails exactly when it matters: the hand covers
the object it pushes (a hidden object is never seen to move), the arm passing over a printed sticker
changes the sticker's visible outline (it looks displaced), and at contact onset the arm and an object of
similar colour merge into one segment whose box jumps. What the robot can check instead is the outcome
of the interaction, as a person does after poking something: once the arm no longer covers a region,
does the region look as it did before the contact?

*Memory.* Per pixel of the working resolution the module keeps the last colour (Lab) seen there while
the arm was not over it (``memory``). At touch onset the memory is frozen (``before``); a touch that
begins while the window of an earlier one is still open joins it (``before`` stays the scene before the
first contact, the window restarts when the last contact ends), so a sequence of pushes is judged
against the scene before it. The area the arm covered while touching, widened by
``candidate_margin``, is the *reached* area.

*Readings*, for ``window`` frames after a contact. A pixel is *changed* when it is clear of the arm
now, was seen before, and its colour differs from ``before`` by more than ``change_threshold``. A
protoobject that is outbody (P(self) < 0.5), at rest (P(O_M) < 0.5 for ``rest_frames`` frames), clear of
the arm (its mask widened by ``ring`` reaches no arm pixel) and mostly seen before (``min_valid`` of its
widened mask) is read as

- **displaced** (O_M = 1) when the changed pixels reach ``moved_frac`` of its widened mask (it stands
  where something else stood before) and it left a place behind: within ``vacated_ring`` around it,
  changed pixels of ``vacated_frac`` of its size were of one of its own colours before. A printed
  sticker that an object was pushed off changed under its mask as much, but left no place of its colour
  behind: it did not move. An object whose own mask (not widened) changed over ``whole_frac`` stands wholly
  somewhere new (pushed further than ``vacated_ring``, or attended only after its push) and needs no
  left place. The changed share leaves out the pixels another seen protoobject's mask covers now
  (``others_cover``), as it leaves out the arm's: an object pushed onto part of a printed sticker
  changes the sticker's ring where it now stands, and the covered print reads as a place of the
  sticker's colour left behind, yet the sticker did not move (traced on proc-train-17);
- **stayed** (O_M = 0) when they stay below ``still_frac`` and it lies in the reached area: the arm
  reached it and it did not move (a fixed object, a sticker under the hand); not when its mask meets
  the image border (unless ``stayed_on_border``): part of it lies out of view, where it may have moved;
  and once per contact (``stayed_once``): the touch is the arm's, wherever it touched, so "reached while
  the arm touched something, and did not move" is one weak observation of the contact, not one per frame
  of the window (a discovered object the hand brushed over lost its use in four frames);
- nothing otherwise.

*Moving away.* A protoobject that has moved (P(O_M) >= 0.5) for ``moving_frames`` frames in a row and
keeps ``moving_clear`` working pixels off the arm's kinematic chain alone (`body_mask`, from
``arm_uv``) and off the stretch of the image border where the arm enters the view (`entry_zone`: the
border within ``entry_radius`` of where the chain's band meets it; there the arm, wider near the camera
than the band, may reach past it) is read at once, whatever its P(self), with changes counted everywhere
off that chain: a
ball set rolling by the push never rests in view, and the visual field, which sees it move while the
body moves, takes it for self. Displaced so, its id joins ``moved_clear``; `PerceptionStack` then treats
it as outbody in Eq. 5 and measures its share in the arm region on the chain alone.

*The arm region* is where the robot itself says its arm may be, no ground truth: pixels whose top-down
P(self) exceeds ``arm_self``, and those within ``arm_radius`` of the arm's chain (``arm_uv``: shoulder,
elbow, wrist and hand tip through the robot's kinematics and camera model; without it, the straight
line prior's core, ``line_core``), widened by ``arm_margin``.

`PerceptionStack` feeds each reading to Eq. 5 as that frame's (B_M = 1, T = 1, O_M = reading) evidence,
so Table II's entries do the rest: displaced after the arm touched -> usable; stayed -> not usable.
Objects pushed by a pushed object are displaced too (the paper's Fig. 4 chain), and a protoobject
attended only after the push is read as well (its place changed though it was never tracked moving).
The departure from the paper (which reads O_M per frame) and its measured effect are in
docs/METHOD.md; ``InteractionConfig(enabled=False)`` restores the paper's per-frame reading.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import cv2
import numpy as np

from .top_down import chain_mask
from .validation import FLAG, FRAMES, POSITIVE, PROBABILITY, Int, Real, Rule, validate

__all__ = ["InteractionConfig", "InteractionCheck", "DISPLACED", "STAYED", "NO_READING", "dilate"]

DISPLACED, STAYED, NO_READING = 1, 0, -1


@dataclass(frozen=True)
class InteractionConfig:
    """Parameters of the before/after contact check (module docstring; docs/METHOD.md "Layer 3")."""

    enabled: bool = True  # O_M of Eq. 5 from this check; False: the paper's per-frame O_M (usability.py's gate)
    change_threshold: float = 14.0  # Lab distance before/after read as changed; noise is ~1 at the working size
    arm_self: float = 0.4  # top-down pixel P(self) above which a pixel may be the arm (without arm_uv); chosen
    line_core: float = 0.5  # line-prior value above which a pixel may be the arm (without arm_uv); chosen
    arm_radius: float = 0.12  # distance to the arm's chain (fraction of the image width) that may be arm; measured
    arm_margin: int = 2  # working pixels the arm region is widened by; chosen (hand and blur)
    ring: int = 1  # working pixels around a mask that also count towards its change; chosen
    moved_frac: float = 0.25  # changed share of the widened mask read as displaced; chosen on proc-train-0..39
    moving_clear: int = 1  # working pixels a moving protoobject's mask must keep from the arm to be read; chosen
    moving_frames: int = 3  # frames a protoobject must have moved (P(O_M) >= 0.5) in a row to be read moving; chosen
    vacated_ring: int = 6  # working pixels around a mask searched for the place it left; chosen (a 5 cm push)
    vacated_frac: float = 0.1  # share (of the widened mask's size) of left-behind pixels a displacement needs; chosen
    whole_frac: float = 0.8  # changed share of the mask itself: it stands wholly somewhere new (no left place needed)
    still_frac: float = 0.1  # changed share below which a reached protoobject stayed; chosen
    min_valid: float = 0.7  # share of the widened mask seen before the contact, needed for a reading; chosen
    rest_frames: int = 5  # frames a protoobject must be still (P(O_M) < 0.5) before its place is read; chosen
    window: int = 150  # frames after a contact during which readings are taken (5 s at 30 Hz); chosen
    candidate_margin: int = 3  # working pixels the area the arm reached while touching is widened by; chosen
    entry_radius: float = 0.12  # border this near (width fraction) the band's border pixels: the arm's entry; chosen
    others_cover: bool = True  # pixels another seen protoobject covers now count as covered (no change); 0.9
    stayed_once: bool = True  # a protoobject reads stayed at most once per contact (False: every frame of the
    # window it qualifies, as displaced does); chosen on the paper scenes' naive runs (docs/METHOD.md)
    stayed_on_border: bool = False  # a mask meeting the image border may be read stayed (False: it may have
    # moved out of view, and is not); chosen on the paper scenes' naive runs (docs/METHOD.md)

    RULES: ClassVar[dict[str, Rule]] = {
        "enabled": FLAG,
        "change_threshold": POSITIVE,
        "arm_self": PROBABILITY,
        "line_core": PROBABILITY,
        "arm_radius": Real(0.0, 1.0),
        "arm_margin": Int(0, 50),
        "ring": Int(0, 50),
        "moving_clear": Int(0, 50),
        "moving_frames": FRAMES,
        "vacated_ring": Int(0, 50),
        "vacated_frac": PROBABILITY,
        "whole_frac": PROBABILITY,
        "moved_frac": Real(0.0, 1.0, lo_open=True),
        "still_frac": PROBABILITY,
        "min_valid": Real(0.0, 1.0, lo_open=True),
        "rest_frames": FRAMES,
        "window": FRAMES,
        "candidate_margin": Int(0, 50),
        "entry_radius": Real(0.0, 1.0),
        "others_cover": FLAG,
        "stayed_once": FLAG,
        "stayed_on_border": FLAG,
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("still_frac", "moved_frac", True),
        ("moved_frac", "whole_frac", True),
    )

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


_KERNELS: dict[int, np.ndarray] = {}


def dilate(mask: np.ndarray, radius: int) -> np.ndarray:
    """``mask`` (bool) widened by ``radius`` pixels (a square structuring element)."""
    mask = np.ascontiguousarray(mask, dtype=bool)
    if radius <= 0:
        return mask
    kernel = _KERNELS.get(radius)
    if kernel is None:
        kernel = _KERNELS.setdefault(radius, np.ones((2 * radius + 1, 2 * radius + 1), np.uint8))
    return cv2.dilate(mask.view(np.uint8), kernel).view(bool)


class InteractionCheck:
    """Per-pixel memory of the scene without the arm, and the before/after reading per protoobject.

    Args:
        shape: (h, w) of the working resolution the masks and images come in.
        config: the check's parameters.
    """

    def __init__(self, shape: tuple[int, int], config: InteractionConfig | None = None) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.config = config or InteractionConfig()
        vv, uu = np.mgrid[0 : self.shape[0], 0 : self.shape[1]].astype(np.float64)
        self._uu, self._vv = uu + 0.5, vv + 0.5  # pixel centres
        self._border = np.zeros(self.shape, dtype=bool)  # the image's outermost pixels
        self._border[[0, -1], :] = True
        self._border[:, [0, -1]] = True
        self.reset()

    def reset(self) -> None:
        """Forget the scene (a new episode)."""
        h, w = self.shape
        self.memory = np.full((h, w, 3), np.nan, dtype=np.float32)
        self.before: np.ndarray | None = None
        self.touching = False
        self.window_left = 0
        self.reached = np.zeros((h, w), dtype=bool)  # where the arm was during the contact(s)
        self._still: dict[int, int] = {}
        self._moving: dict[int, int] = {}
        self.last_frac = np.zeros(0)
        #: ids read displaced while moving clear of the arm's kinematic chain (see ``update``'s ``chain``)
        self.moved_clear: set[int] = set()
        self.stayed: set[int] = set()  # ids read stayed since the last touch onset (``stayed_once``)
        self._chain: np.ndarray | None = None
        self._body: np.ndarray | None = None
        self._drawn = False  # `_body` was drawn by this frame's `arm_region`
        self._seen_of: np.ndarray | None = None  # the `before` that `_seen` was derived from
        self._seen: tuple[np.ndarray, np.ndarray] = (np.zeros(0, dtype=bool), np.zeros(0))

    def arm_region(
        self, p_self: np.ndarray | None, line: np.ndarray | None, arm_uv: np.ndarray | None = None
    ) -> np.ndarray:
        """(h, w) bool at the working size: the pixels that may be the arm, widened by ``arm_margin``.

        The pixels where ``p_self`` (the top-down pixel P(self)) exceeds ``arm_self``, and with ``arm_uv``
        (the arm's chain in working pixels, from the robot's kinematics) those within ``arm_radius`` of
        it, or without it those where the straight ``line`` prior exceeds ``line_core``."""
        c = self.config
        arm = np.zeros(self.shape, dtype=bool) if p_self is None else p_self > c.arm_self
        if arm_uv is not None and len(arm_uv) >= 2:
            # (widening distributes over the union: the chain's part is `body_mask`, drawn once a frame)
            return dilate(arm, c.arm_margin) | self._chain_region(arm_uv, fresh=True)
        if line is not None:
            arm |= line > c.line_core
        return dilate(arm, c.arm_margin)

    def _chain_region(self, chain: np.ndarray | None, fresh: bool = False) -> np.ndarray:
        """`body_mask` of ``chain`` for this frame, drawn once: ``fresh`` (from `arm_region`) draws it anew
        and lets the next `update` with the same array reuse it."""
        if fresh or self._body is None or chain is not self._chain:
            c = self.config
            self._drawn = fresh
            self._chain = chain
            self._body = (
                np.zeros(self.shape, dtype=bool)
                if chain is None
                else dilate(chain_mask(chain, self.shape, c.arm_radius * self.shape[1]), c.arm_margin)
            )
        return self._body

    def _left_behind(self, lab: np.ndarray, mask: np.ndarray, region: np.ndarray, changed: np.ndarray) -> float:
        """Share (of ``region``'s size) of the pixels around a protoobject, within ``vacated_ring`` of its
        widened mask, that were of one of its own colours before the contact (within ``change_threshold``
        of a pixel of its mask now) and have changed: the place it left.
        A printed sticker uncovered by an object moving off it changed under its mask too, but left no
        place of its own colour behind (it did not move)."""
        c = self.config
        assert self.before is not None
        around = dilate(region, c.vacated_ring) & ~region & changed
        if not around.any():
            return 0.0
        own = lab[mask]  # its colours now (faces in light and shade), (m, 3)
        d2 = np.sum((self.before[around][:, None, :] - own[None, :, :]) ** 2, axis=-1)
        was_own = d2.min(axis=1) <= c.change_threshold**2
        return float(np.count_nonzero(was_own)) / float(np.count_nonzero(region))

    def _before_seen(self) -> tuple[np.ndarray, np.ndarray]:
        """(h, w) bool, the pixels seen before the contact, and ``before`` with 0 where unseen
        (``np.nan_to_num``); derived once per frozen ``before``."""
        before = self.before
        assert before is not None
        if self._seen_of is not before:
            self._seen_of = before
            self._seen = (~np.isnan(before[..., 0]), np.nan_to_num(before))
        return self._seen

    def body_mask(self) -> np.ndarray:
        """(h, w) bool: the pixels within ``arm_radius`` of this frame's chain (``update``'s ``chain``),
        widened by ``arm_margin``: where the arm is by the body model alone (all False without a chain).
        Drawn once a frame, by `arm_region` or on first use."""
        return self._chain_region(self._chain)

    def entry_zone(self) -> np.ndarray:
        """(h, w) bool: the image border where the arm enters the view, the border pixels within
        ``entry_radius`` (of the width) of those `body_mask` covers (where the chain's band meets the
        border). Near the camera the arm is wider in the image than the chain's band, so a region touching
        the border there may be the arm reaching past the band; elsewhere on the border it is something
        that left the band (a ball rolling out of view)."""
        border = self._border
        return border & dilate(border & self.body_mask(), int(round(self.config.entry_radius * self.shape[1])))

    def update(
        self,
        lab: np.ndarray,
        arm: np.ndarray,
        touching: bool,
        ids: np.ndarray,
        masks: list[np.ndarray],
        p_moving: np.ndarray,
        p_self: np.ndarray,
        chain: np.ndarray | None = None,
    ) -> np.ndarray:
        """One frame; return the reading per slot (``DISPLACED``, ``STAYED`` or ``NO_READING``).

        Args:
            lab: (h, w, 3) float32 Lab image at the working size.
            arm: (h, w) bool, the arm region (`arm_region`).
            touching: the arm touches something this frame (held P(T) > 0.5).
            ids: (K,) protoobject ids (-1: empty slot).
            masks: K (h, w) bool masks at the working size (empty or all-False when not seen).
            p_moving, p_self: (K,) P(O_M) and P(self) of each slot.
            chain: (n, 2) the arm's chain in working pixels (``arm_uv``, from the robot's kinematics), or
                None. With it, a protoobject moving for ``moving_frames`` frames whose mask keeps
                ``moving_clear`` off `body_mask` (and off the arm's `entry_zone` on the border) is read at
                once, whatever its P(self): something that moves on its own away from the arm after a contact (a ball rolling
                off) is not the arm, though the visual field, which sees it move while the body moves,
                takes it for self. Its id joins ``moved_clear``.
        """
        c = self.config
        k = len(ids)
        if not (self._drawn and chain is self._chain):  # `arm_region` drew this frame's chain, or it is drawn on use
            self._chain, self._body = chain, None
        self._drawn = False
        out = np.full(k, NO_READING, dtype=np.int64)
        self.last_frac = np.full(k, np.nan)  # changed share of each slot's mask this frame (diagnostics)
        seen = [i for i in range(k) if ids[i] >= 0 and masks[i].size and masks[i].any()]
        for i in seen:  # consecutive still and moving frames, by protoobject id
            pid = int(ids[i])
            still = p_moving[i] < 0.5
            self._still[pid] = self._still.get(pid, 0) + 1 if still else 0
            self._moving[pid] = 0 if still else self._moving.get(pid, 0) + 1
        if len(self._still) > 4 * max(k, 1):  # forget ids no longer in memory (bounded)
            keep = {int(ids[i]) for i in seen}
            self._still = {pid: n for pid, n in self._still.items() if pid in keep}
            self._moving = {pid: n for pid, n in self._moving.items() if pid in keep}
            self.moved_clear &= keep
        if touching:  # no readings while touching
            if not self.touching:
                self.stayed.clear()  # a new contact: its outcome may be read stayed once more
            if not self.touching and self.window_left <= 0:  # onset: freeze the scene as it was before
                self.before = self.memory.copy()
                self.reached[:] = False
            self.touching = True
            self.reached |= dilate(arm, c.candidate_margin)
            return out
        if self.touching:  # the contact ended: read its outcome for a while
            self.touching = False
            self.window_left = c.window
        cv2.copyTo(lab, (~arm).view(np.uint8), self.memory)  # in place, off the arm (np.copyto's broadcast is slower)
        if self.window_left <= 0 or self.before is None:
            return out
        self.window_left -= 1
        near_arm = dilate(arm, c.ring)  # a mask widened by ring reaches the arm iff it meets this
        far_body: np.ndarray | None = None
        entry: np.ndarray | None = None
        valid: np.ndarray | None = None
        recoloured: np.ndarray | None = None
        changed: dict[bool, np.ndarray] = {}  # changed pixels off the arm region (False) or off the chain (True)
        others: np.ndarray | None = None  # per pixel, how many seen protoobjects' masks cover it now
        for i in seen:
            pid = int(ids[i])
            free = False
            if chain is not None and self._moving.get(pid, 0) >= c.moving_frames:
                if far_body is None or entry is None:
                    far_body = dilate(self.body_mask(), c.moving_clear)
                    entry = self.entry_zone()
                m = masks[i]  # off the border where the arm enters the view too (it may reach past the band there)
                free = not (m & far_body).any() and not (m & entry).any()
            if not free and (
                p_self[i] >= 0.5 or self._still.get(pid, 0) < c.rest_frames or (masks[i] & near_arm).any()
            ):
                continue  # believed self, not yet at rest, or the arm is (still) over or next to it: wait
            if valid is None:
                valid, before_px = self._before_seen()
            region = dilate(masks[i], c.ring)
            n_region = int(region.sum())
            if n_region == 0 or int((region & valid).sum()) < c.min_valid * n_region:
                continue
            if free not in changed:
                if recoloured is None:  # seen before and of another colour now, wherever the arm is
                    sq = lab - before_px
                    sq *= sq
                    # the channels summed in np.sum's order, without its slow reduction over a 3-long axis
                    diff = np.sqrt(sq[..., 0] + sq[..., 1] + sq[..., 2])
                    recoloured = (diff > c.change_threshold) & valid
                changed[free] = recoloured & ~(far_body if free and far_body is not None else arm)
            moved = changed[free]
            counted = moved & region
            if c.others_cover:  # where another seen protoobject stands now is covered, as under the arm
                if others is None:
                    others = np.zeros(self.shape, dtype=np.int16)
                    for j in seen:
                        others += masks[j]
                counted &= others <= masks[i]  # no mask but its own covers the pixel
            frac = float(counted.sum()) / n_region
            self.last_frac[i] = frac
            if frac >= c.moved_frac and (
                free
                or float((moved & masks[i]).sum()) / max(int(masks[i].sum()), 1) >= c.whole_frac
                or self._left_behind(lab, masks[i], region, moved) >= c.vacated_frac
            ):
                out[i] = DISPLACED
                if free:
                    self.moved_clear.add(pid)
            elif (
                not free
                and frac <= c.still_frac
                and (masks[i] & self.reached).any()
                and (c.stayed_on_border or not (masks[i] & self._border).any())
                and not (c.stayed_once and pid in self.stayed)
            ):
                out[i] = STAYED
                self.stayed.add(pid)
        return out
