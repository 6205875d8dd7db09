"""Section III-B: the working memory of protoobjects (slots, inhibition of return, re-identification) and O_M.

``n_slots`` slots hold the protoobjects attention attends to, frame after frame:

* **Association.** Each slot is associated with the segment that best matches it by box overlap,
  centroid distance and colour (greedy, best pair first). A slot whose segment's colour has drifted
  more than ``match_max_colour`` from the colour it first held holds another protoobject: a new id, or
  the id of one remembered at that place, of that colour (re-identification, below).
* **Forgetting and inhibition of return.** A slot unmatched for ``max_missing`` frames is freed, and
  its place is inhibited for ``ior_frames`` frames, so attention moves on.
* **Filling.** Free slots take the most salient unattended, uninhibited segments; when all slots are
  taken, a candidate replaces the least salient slot only if it is ``replace_margin`` times more
  salient and that slot is at least ``min_age`` frames old.
* **Re-identification** (``recall_frames`` > 0, on by default; 0 turns it off): a protoobject that left
  memory is remembered that many frames, and a new slot within ``recall_dist`` of its place and of its
  colour takes back its id and age instead of starting anew (``recall_over_ior``: exempt from
  inhibition of return), if the new segment is at most ``recall_max_growth`` times the largest area it
  had shown (an arm, or the table, covering its place is not it); in ``PerceptionStack`` it also takes back the usability gate's counts, and its
  P(self) and P(usable) with ``recall_beliefs`` (off: they start afresh) or when it is *known*.
* **Known protoobjects** (`hold`): the ids the stack names, those discovered usable (P(usable) above
  ``recall_known``), are remembered without end once forgotten, at the place and colour they were last
  attended, so what was learned of an object survives the arm covering it, a change of slot and any
  time out of attention while it stays where it was left. A known protoobject's slot whose segment grows
  beyond ``recall_max_growth`` times the largest area it has shown has slid onto what lies around or
  over it (the table it fell from, the arm): like a colour drift, the slot starts another protoobject.
* **O_M** per protoobject: a soft ramp of the rigid translation of its box over ``history`` frames
  (``rigid_shift``: edges on the image border do not count, and the two edges of an axis must move
  together, so an arm covering one side of a still object is not motion).
"""

from __future__ import annotations

import numpy as np

from .attention_config import AttentionConfig
from .jit import kernel
from .segmentation import Segments, norm_rows, rigid_shift

__all__ = ["WorkingMemory", "box_iou"]

#: A forgotten protoobject: (id, centroid, last colour, first colour, age, frames left, area).
Recalled = tuple[int, np.ndarray, np.ndarray, np.ndarray, int, int, float]


class WorkingMemory:
    """A K-slot working memory over the segments of a ``Segmentation`` of one working resolution."""

    def __init__(self, work_shape: tuple[int, int], config: AttentionConfig | None = None) -> None:
        self.config = config or AttentionConfig()
        self.wh, self.ww = int(work_shape[0]), int(work_shape[1])
        self.diag = float(np.hypot(self.wh, self.ww))
        self.px_scale = self.ww / 160.0
        self.reset()

    def reset(self) -> None:
        """Empty every slot and forget the inhibited places and the remembered protoobjects."""
        k = self.config.n_slots
        self._next_id = 0
        self.valid = np.zeros(k, dtype=bool)
        self.ids = np.full(k, -1, dtype=np.int64)
        self.bbox = np.zeros((k, 4))
        self.centroid = np.zeros((k, 2))
        self.area = np.zeros(k)
        self.area_max = np.zeros(k)  # the largest area the slot's protoobject has shown (since it is known)
        self.colour = np.zeros((k, 3))
        self.colour0 = np.zeros((k, 3))  # colour when the slot's protoobject was first attended
        self.sal = np.zeros(k)
        self.age = np.zeros(k, dtype=np.int64)
        self.missing = np.zeros(k, dtype=np.int64)
        self._hist = np.zeros((k, self.config.history + 1, 4))  # box edges x0, y0, x1, y1
        self._hist_area = np.zeros((k, self.config.history + 1))
        self._hist_n = np.zeros(k, dtype=np.int64)
        self._ior: list[tuple[np.ndarray, int]] = []  # (centre u, v), frames left
        self._recall: list[Recalled] = []
        self._held: frozenset[int] = frozenset()
        self.last_displacement = np.zeros(k)

    def hold(self, ids: list[int]) -> None:
        """Remember these ids without end once forgotten (the known protoobjects; the module docstring).

        A slot whose id is newly held measures its largest area from now: what it showed before it was
        known (a segment merged with the table or the arm while it was being learned) is not its size."""
        held = frozenset(ids)
        if held != self._held:
            newly = self.valid & np.isin(self.ids, list(held - self._held))
            self.area_max[newly] = self.area[newly]
        self._held = held

    def remembered_ids(self) -> list[int]:
        """Ids of the forgotten protoobjects still remembered for re-identification."""
        return [r[0] for r in self._recall]

    def update(self, segs: Segments) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One frame: associate, age, forget and fill the slots from ``segs``.

        Returns (assigned, new, restored, p_moving), each (K,): the index into ``segs.ids`` of each
        slot's segment (-1: none), whether the slot got a new protoobject, whether that one was
        re-identified, and P(O_M)."""
        k = self.config.n_slots
        assigned, taken = self._associate(segs)
        self._ior = [(p, t - 1) for p, t in self._ior if t > 1]
        held = self._held
        self._recall = [
            r if r[0] in held else (*r[:5], r[5] - 1, r[6]) for r in self._recall if r[5] > 1 or r[0] in held
        ]
        new = np.zeros(k, dtype=bool)
        restored = np.zeros(k, dtype=bool)
        self._age_slots(segs, assigned, new, restored)
        self._fill(segs, assigned, taken, new, restored)
        return assigned, new, restored, self._slot_motion(assigned)

    def _associate(self, segs: Segments) -> tuple[np.ndarray, np.ndarray]:
        """Greedy best-first matching of slots to segments by overlap, position and colour."""
        c = self.config
        k = c.n_slots
        assigned = np.full(k, -1, dtype=np.int64)  # index into segs.ids
        taken = np.zeros(len(segs.ids), dtype=bool)
        if not (self.valid.any() and len(segs.ids)):
            return assigned, taken
        iou = box_iou(self.bbox, segs.box)
        dist = norm_rows(self.centroid[:, None, :] - segs.centroid[None], 2) / self.diag
        cdist = norm_rows(self.colour[:, None, :] - segs.lab[None], 2)
        m = (
            c.w_match_overlap * iou
            + c.w_match_position * (1 - dist / c.match_max_dist)
            + c.w_match_colour * (1 - cdist / c.match_max_colour)
        )
        ok = (dist < c.match_max_dist) & (cdist < c.match_max_colour) & self.valid[:, None]
        # the best remaining pair, again and again: the allowed pairs in one sort, best first (a stable
        # sort, so equal scores keep np.argmax's order), each taken unless its slot or segment is
        order = np.argsort(np.where(ok, -m, np.inf), axis=None, kind="stable")[: int(np.count_nonzero(ok))]
        n_seg = m.shape[1]
        for f in order.tolist():
            i, j = divmod(f, n_seg)  # row, column
            if assigned[i] < 0 and not taken[j]:
                assigned[i] = j
                taken[j] = True
        return assigned, taken

    def _age_slots(self, segs: Segments, assigned: np.ndarray, new: np.ndarray, restored: np.ndarray) -> None:
        """Update matched slots (a colour drift starts another protoobject: a new one, or one remembered
        there), age and free unmatched ones."""
        c = self.config
        # every slot's colour drift at once (norm_rows: the numbers of np.linalg.norm per slot); the loop
        # changes a slot's first colour only after reading its own drift
        drift = np.zeros(c.n_slots, dtype=bool)
        if len(segs.ids):
            dist = norm_rows(segs.lab[np.maximum(assigned, 0)] - self.colour0, 1)
            drift = (assigned >= 0) & (dist > c.match_max_colour)
            if self._held:  # a known protoobject's slot grown onto what covers its place: not it any more
                grown = segs.area[np.maximum(assigned, 0)] > c.recall_max_growth * self.area_max
                drift |= (assigned >= 0) & grown & np.isin(self.ids, list(self._held))
        for i in range(c.n_slots):
            if not self.valid[i]:
                continue
            j = assigned[i]
            if drift[i]:
                # the slot drifted onto something of another colour than it first held: another
                # protoobject, new or one remembered there (the arm leaving an object it covered)
                left = int(self.ids[i])
                self._forget(i)
                if self._take(i, segs.centroid[j], segs.lab[j], float(segs.area[j]), exclude=left):
                    restored[i] = True
                    self.age[i] -= 1  # aged below with every slot
                else:
                    self.age[i] = -1
                self._hist_n[i] = 0
                new[i] = True
            if j < 0:
                self.missing[i] += 1
                if self.missing[i] > c.max_missing:
                    self._ior.append((self.centroid[i].copy(), c.ior_frames))
                    self._forget(i)
                    self.valid[i] = False
                    self.ids[i] = -1
            self.age[i] += 1
        # the matched slots take their segments all at once (each slot's fields are its own, and the loop
        # above reads only a slot's state from before its segment)
        matched = np.flatnonzero(assigned >= 0)
        self._set_slot(segs, matched, assigned[matched])
        self.missing[matched] = 0

    def _candidates(self, segs: Segments, taken: np.ndarray) -> np.ndarray:
        """Salient unattended segments off inhibited places and attended boxes, most salient first."""
        c = self.config
        cand = np.flatnonzero(~taken & (segs.seg_score >= c.min_saliency) & segs.salient)
        if not len(cand):
            return cand
        if self._ior:
            centres = np.array([p for p, _ in self._ior])  # (np.stack's array, without its Python-level cost)
            dd = norm_rows(segs.centroid[cand][:, None, :] - centres[None], 2) / self.diag
            free_of_ior = (dd >= c.match_max_dist).all(axis=1)
            if c.recall_over_ior and self._recall:  # a forgotten protoobject back: not inhibited
                free_of_ior |= self._recallable(segs.centroid[cand], segs.lab[cand], segs.area[cand])
            cand = cand[free_of_ior]
        if self.valid.any() and len(cand):  # not on an attended protoobject
            inside = box_iou(segs.box[cand], self.bbox[self.valid]) > 0.2
            cand = cand[~inside.any(axis=1)]
        return cand[np.argsort(-segs.seg_score[cand], kind="stable")]

    def _fill(
        self, segs: Segments, assigned: np.ndarray, taken: np.ndarray, new: np.ndarray, restored: np.ndarray
    ) -> None:
        """Free slots, then the weakest old slot, take the candidates (inhibiting the replaced place)."""
        c = self.config
        for j in self._candidates(segs, taken):
            free = np.flatnonzero(~self.valid)
            if len(free):
                i = int(free[0])
            else:
                weak = np.where(self.age >= c.min_age, self.sal, np.inf)
                i = int(np.argmin(weak))
                if not segs.seg_score[j] > c.replace_margin * weak[i]:
                    break
                self._ior.append((self.centroid[i].copy(), c.ior_frames))
                self._forget(i)
            self.valid[i] = True
            self.missing[i] = 0
            self._hist_n[i] = 0
            # assigned, not or-ed: a slot that took back an id by a colour drift this frame may be replaced
            restored[i] = self._take(i, segs.centroid[j], segs.lab[j], float(segs.area[j]))
            new[i] = True
            assigned[i] = j
            self._set_slot(segs, i, j)

    def _take(self, i: int, cent: np.ndarray, lab: np.ndarray, area: float, exclude: int = -1) -> bool:
        """Give slot ``i`` a new id, or a forgotten protoobject's id (not ``exclude``), age and first
        colour if it is back near its place, of its colour (then True)."""
        r = self._recall_match(cent, lab, area, exclude)
        if r is None:
            self.ids[i] = self._next_id
            self._next_id += 1
            self.age[i] = 0
            self.colour0[i] = lab
            self.area_max[i] = area
            return False
        rec = self._recall.pop(r)
        self.ids[i] = rec[0]
        self.age[i] = rec[4]
        self.colour0[i] = rec[3]
        self.area_max[i] = max(rec[6], area)
        return True

    def _forget(self, i: int) -> None:
        """Remember slot ``i``'s protoobject for ``recall_frames`` frames after it leaves memory."""
        c = self.config
        if c.recall_frames > 0 and self.ids[i] >= 0:
            self._recall.append(
                (
                    int(self.ids[i]),
                    self.centroid[i].copy(),
                    self.colour[i].copy(),
                    self.colour0[i].copy(),
                    int(self.age[i]),
                    c.recall_frames,
                    float(self.area_max[i]),
                )
            )

    def _recall_match(self, cent: np.ndarray, lab: np.ndarray, area: float, exclude: int = -1) -> int | None:
        """Index of the nearest remembered protoobject (other than id ``exclude``) within ``recall_dist``,
        of the same colour and at most ``recall_max_growth`` times smaller than ``area``."""
        c = self.config
        best, best_d = None, np.inf
        for n, (pid, rc, col, col0, _, _, a) in enumerate(self._recall):
            if pid == exclude or area > c.recall_max_growth * a:
                continue
            d = float(np.linalg.norm(cent - rc)) / self.diag
            cd = min(float(np.linalg.norm(lab - col)), float(np.linalg.norm(lab - col0)))
            if d < c.recall_dist and cd < c.match_max_colour and d < best_d:
                best, best_d = n, d
        return best

    def _recallable(self, cent: np.ndarray, lab: np.ndarray, area: np.ndarray) -> np.ndarray:
        """(n,) bool: ``_recall_match(cent[n], lab[n], area[n]) is not None`` for n points at once (the
        same distances, by ``norm_rows``)."""
        c = self.config
        rc = np.array([r[1] for r in self._recall])
        col = np.array([r[2] for r in self._recall])
        col0 = np.array([r[3] for r in self._recall])
        grown = area[:, None] > c.recall_max_growth * np.array([r[6] for r in self._recall])[None]
        d = norm_rows(cent[:, None, :] - rc[None], 2) / self.diag
        cd = np.minimum(norm_rows(lab[:, None, :] - col[None], 2), norm_rows(lab[:, None, :] - col0[None], 2))
        return ((d < c.recall_dist) & (cd < c.match_max_colour) & ~grown).any(axis=1)

    def _set_slot(self, segs: Segments, i: int | np.ndarray, j: int | np.ndarray) -> None:
        """Slot(s) ``i`` take segment(s) ``j`` (an index each, or arrays of distinct slots and their segments)."""
        self.bbox[i] = segs.box[j]
        self.centroid[i] = segs.centroid[j]
        self.area[i] = segs.area[j]
        self.area_max[i] = np.maximum(self.area_max[i], segs.area[j])
        self.colour[i] = segs.lab[j]
        self.sal[i] = segs.seg_score[j]
        self._hist[i, 1:] = self._hist[i, :-1].copy()
        self._hist[i, 0, :2] = segs.box[j, :2]  # edges x0, y0, x1, y1
        self._hist[i, 0, 2:] = segs.box[j, :2] + segs.box[j, 2:4]
        self._hist_area[i, 1:] = self._hist_area[i, :-1].copy()
        self._hist_area[i, 0] = segs.area[j]
        self._hist_n[i] += 1

    def _slot_motion(self, assigned: np.ndarray) -> np.ndarray:
        """P(O_M): soft ramp of the rigid translation (``rigid_shift``) of each slot's box over
        ``history`` frames; 0.5 (unknown) when its area changed by more than ``max_area_ratio`` over
        that time (partly occluded, or merged with / split from a neighbour)."""
        c = self.config
        n = np.minimum(self._hist_n, c.history + 1)
        idx = np.maximum(n - 1, 0)
        rows = np.arange(c.n_slots)
        disp = rigid_shift(self._hist[:, 0], self._hist[rows, idx], self.ww, self.wh, c.border_one_edge) / self.px_scale
        ramp = ((disp - c.move_low) / (c.move_high - c.move_low)).clip(0.0, 1.0)
        if c.max_area_ratio < np.inf:  # (off by default: no ratio exceeds infinity)
            a0, a1 = self._hist_area[:, 0], self._hist_area[rows, idx]
            ratio = np.maximum(a0, a1) / np.maximum(np.minimum(a0, a1), 1.0)
            ramp = np.where(ratio > c.max_area_ratio, 0.5, ramp)  # occluded / merged: motion unknown
        seen = self.valid & (assigned >= 0) & (n >= 2)
        self.last_displacement = np.where(seen, disp, 0.0)
        return np.where(seen, ramp, 0.0)


@kernel
def box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes (x, y, w, h): a (n, 4), b (m, 4) -> (n, m) (the union at least 1e-9)."""
    n, m = a.shape[0], b.shape[0]
    out = np.empty((n, m))
    for i in range(n):
        ax0, ay0 = a[i, 0], a[i, 1]
        ax1, ay1 = ax0 + a[i, 2], ay0 + a[i, 3]
        for j in range(m):
            bx0, by0 = b[j, 0], b[j, 1]
            bx1, by1 = bx0 + b[j, 2], by0 + b[j, 3]
            iw = max(min(ax1, bx1) - max(ax0, bx0), 0.0)
            ih = max(min(ay1, by1) - max(ay0, by0), 0.0)
            inter = iw * ih
            union = a[i, 2] * a[i, 3] + b[j, 2] * b[j, 3] - inter
            out[i, j] = inter / max(union, 1e-9)
    return out
