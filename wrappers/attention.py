"""Attention: bottom-up saliency, protoobject segmentation and the working memory (section III-B).

Per frame, on the whole image at once (numpy / OpenCV, no per-pixel Python), at a working
resolution of ``work_width`` pixels across (the image is area-averaged down; masks and the saliency
map are returned at full resolution):

1. **Segments.** The image is smoothed, each pixel is labelled by colour (hue bin when saturated,
   intensity bin otherwise) and the connected regions of equal label are the segments (pixels on a
   label boundary belong to none). Segments smaller than ``min_area_frac`` or larger than
   ``max_area_frac`` of the image, or touching more than ``max_borders`` image borders (table,
   floor), are background and dropped; so are the pieces of a static background (table, wall) the
   arm cuts off (segments within ``background_colour_dist`` of a remembered background colour).
2. **Saliency** of each segment: a weighted sum of colour contrast (chroma distance to the image
   mean), intensity contrast (lightness distance to the image mean), colour bias (similarity to
   reference colours, or chroma when none are given) and optical flow (mean frame-difference motion
   under the segment, from low-resolution frame differencing). The pixel saliency map is each
   segment's score on its pixels, in [0, 1].
3. **Working memory** of ``n_slots`` protoobjects. Each slot is associated with the segment that best
   matches it by box overlap, centroid distance and colour; a slot unmatched for ``max_missing``
   frames is freed, and its place is inhibited for ``ior_frames`` frames (inhibition of return), so
   attention moves on; a slot whose segment's colour has drifted more than ``match_max_colour``
   from the colour it first held is a new protoobject (new id). Free slots take the most salient unattended, uninhibited segments; when all
   slots are taken, a candidate replaces the least salient slot only if it is ``replace_margin``
   times more salient and that slot is at least ``min_age`` frames old. Re-identification
   (``recall_frames`` > 0, on by default; 0 turns it off): a protoobject that left memory is remembered
   that many frames, and a new slot within ``recall_dist`` of its place and of its colour takes back its
   id and age instead of starting anew; in ``PerceptionStack`` it also takes back the usability gate's
   counts, and its P(self) and P(usable) only with ``recall_beliefs`` (off: they start afresh).
4. **O_M** per protoobject: a soft ramp of the rigid translation of its box over ``history`` frames
   (``rigid_shift``: edges on the image border do not count, and the two edges of an axis must move
   together, so an arm covering one side of a still object is not motion), and **V_M** per pixel:
   the frame-difference motion, raised to each salient segment's two-frame rigid shift on its pixels
   (salient by contrast and colour bias alone, so the table cut into pieces by the arm does not count) and to
   each protoobject's P(O_M) on its mask (the saliency map with motion is the visual input of the
   self grid; a uniform arm shows frame differences only on its outline).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np

__all__ = ["AttentionConfig", "Attention", "AttentionOutput"]


@dataclass(frozen=True)
class AttentionConfig:
    """Parameters of saliency, segmentation and working memory (METHOD.md "Visual cues")."""

    n_slots: int = 6  # working-memory capacity K; paper Figs. 4 and 6 (six tracked protoobjects)
    work_width: int = 80  # width of the working resolution (pixels); chosen (speed), see METHOD.md "Left open"
    blur: int = 3  # box blur (pixels) before labelling; chosen, see METHOD.md "Left open"
    hue_bins: int = 12  # hue bins of chromatic pixels; chosen, idem
    min_saturation: int = 70  # HSV saturation (0-255) above which a pixel is chromatic; chosen, idem
    min_value: int = 40  # HSV value below which a pixel is dark (achromatic); chosen, idem
    value_bins: int = 5  # lightness bins of achromatic pixels; chosen, idem
    min_area_frac: float = 0.0008  # smallest segment, fraction of image area; chosen, idem
    max_area_frac: float = 0.3  # largest segment (bigger is background); chosen, idem
    max_borders: int = 3  # a segment touching more image borders is background (table); chosen
    background_static_frames: int = 60  # frames (2 s) without change that make a pixel background; chosen
    background_min_frac: float = 0.05  # a dropped segment this large gives a background colour; chosen
    background_colour_dist: float = 6.0  # Lab distance to a background colour that is background; chosen
    background_memory: int = 300  # frames a background colour is remembered; chosen
    w_colour: float = 0.3  # weight of colour contrast; chosen (saliency weights), idem
    w_intensity: float = 0.2  # weight of intensity contrast; chosen, idem
    w_bias: float = 0.2  # weight of colour bias; chosen, idem
    w_motion: float = 0.3  # weight of optical flow (frame differencing); chosen, idem
    reference_colours: tuple[tuple[int, int, int], ...] = ()  # RGB colour-bias references; chosen, idem
    motion_low: float = 8.0  # colour-level difference read as no motion; chosen (flow threshold), idem
    motion_high: float = 40.0  # colour-level difference read as full motion; chosen, idem
    match_max_dist: float = 0.06  # centroid distance (fraction of image diagonal) for a match; chosen
    match_max_colour: float = 25.0  # Lab distance for a match; chosen, idem
    max_area_ratio: float = float("inf")  # area change beyond which P(O_M) = 0.5; off (it hid pushes)
    w_match_overlap: float = 1.0  # association weight of box IoU; chosen, idem
    w_match_position: float = 1.0  # association weight of centroid closeness; chosen, idem
    w_match_colour: float = 0.5  # association weight of colour closeness; chosen, idem
    max_missing: int = 8  # frames a slot survives unmatched; chosen, idem
    ior_frames: int = 30  # frames a freed place stays inhibited; chosen, idem
    replace_margin: float = 1.5  # saliency ratio needed to replace a full memory's weakest slot; chosen
    min_age: int = 30  # frames before a slot may be replaced; chosen, idem
    min_saliency: float = 0.15  # segments below this score are not attended; chosen, idem
    min_static_saliency: float = 0.1  # contrast + bias a segment needs to be attended or fill V_M; chosen
    history: int = 5  # frames over which protoobject displacement is measured; chosen, idem
    move_low: float = 0.8  # displacement (pixels at 160 wide) read as still; chosen, idem
    move_high: float = 2.0  # displacement (pixels at 160 wide) read as moving; chosen, idem
    border_one_edge: bool = True  # a box cut by the image border moves with its one free edge; chosen
    segment_move_low: float = 1.0  # two-frame shift of a segment (px at 160 wide) read as still; chosen
    segment_move_high: float = 2.5  # two-frame shift of a segment read as moving (V_M fill); chosen
    refine_masks: bool = True  # full-resolution masks keep only pixels of the segment's colour bin; chosen
    mask_background_dist: float = 12.0  # Lab distance to a background colour that drops a mask pixel; chosen
    background_bin: bool = True  # pixels within mask_background_dist of a background colour: own class; chosen
    min_thickness: int = 2  # narrower segments (working pixels) are colour fringes along edges; chosen
    recall_frames: int = 150  # frames a forgotten protoobject is remembered to re-identify it (0: off); chosen, docs/RESULTS.md
    recall_beliefs: bool = False  # a re-identified protoobject also takes back P(self), P(usable); chosen, idem
    recall_dist: float = 0.1  # centroid distance (fraction of diagonal) to re-identify it; chosen
    recall_over_ior: bool = True  # a re-identified protoobject is exempt from inhibition of return; chosen

    def __post_init__(self) -> None:
        if self.n_slots < 1:
            raise ValueError(f"AttentionConfig.n_slots must be >= 1, got {self.n_slots}")
        if not 0 < self.min_area_frac < self.max_area_frac <= 1:
            raise ValueError("AttentionConfig: 0 < min_area_frac < max_area_frac <= 1 is required")
        if self.motion_high <= self.motion_low or self.move_high <= self.move_low:
            raise ValueError("AttentionConfig: each *_high must exceed its *_low")
        if self.history < 1 or self.work_width < 8:
            raise ValueError("AttentionConfig: history >= 1 and work_width >= 8 are required")
        if self.recall_frames < 0 or self.recall_dist < 0:
            raise ValueError(f"AttentionConfig: recall_frames and recall_dist must be >= 0, got "
                             f"{self.recall_frames}, {self.recall_dist}")


@dataclass
class AttentionOutput:
    """What attention reports for one frame."""

    saliency: np.ndarray  # (H, W) float32 in [0, 1]
    motion: np.ndarray  # (h, w) float32 frame-difference motion in [0, 1], working resolution
    # (H, W) int32 segment label per pixel (0: none); with refine_masks (at a reduced working
    # resolution) only the attended segments' refined pixels carry their label
    labels: np.ndarray
    labels_work: np.ndarray  # (h, w) int32 segment labels at the working resolution
    segment_moving: np.ndarray  # (n_labels,) rigid-shift motion of every segment in [0, 1]
    valid: np.ndarray  # (K,) bool
    ids: np.ndarray  # (K,) int64 protoobject id (-1 when empty)
    new: np.ndarray  # (K,) bool, slot got a new protoobject this frame
    segment: np.ndarray  # (K,) int segment label of each slot this frame (0 when not seen)
    bbox: np.ndarray  # (K, 4) float x, y, w, h pixels
    centroid: np.ndarray  # (K, 2) float u, v pixels
    area: np.ndarray  # (K,) float pixels
    colour: np.ndarray  # (K, 3) float mean Lab
    slot_saliency: np.ndarray  # (K,) float
    p_moving: np.ndarray  # (K,) float P(O_M)
    age: np.ndarray  # (K,) frames each slot's protoobject has been in memory
    masks: list[np.ndarray] = field(default_factory=list)  # K (H, W) bool masks (empty when invalid)
    # (K,) bool, the new slot took back a forgotten protoobject's id and age (re-identification)
    restored: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))


class Attention:
    """Saliency, protoobject segmentation and a K-slot working memory on (H, W, 3) uint8 frames."""

    def __init__(self, image_shape: tuple[int, int], config: AttentionConfig | None = None) -> None:
        self.config = config or AttentionConfig()
        self.h, self.w = int(image_shape[0]), int(image_shape[1])
        self.ww = min(self.w, self.config.work_width)
        self.wh = max(1, int(round(self.h * self.ww / self.w)))
        self._to_full = (self.w / self.ww, self.h / self.wh)
        self._diag = float(np.hypot(self.wh, self.ww))
        c = self.config
        levels = np.arange(256, dtype=np.int64)  # hue is 0-179 in 8-bit HSV
        self._hue_lut = np.clip((levels * c.hue_bins) // 180, 0, 255).astype(np.uint8)
        self._val_lut = np.clip(c.hue_bins + (levels * c.value_bins) // 256, 0, 255).astype(np.uint8)
        self._px_scale = self.ww / 160.0
        self._levels = np.arange(256, dtype=np.float32)  # 8-bit levels, for the background tables
        # frame-difference ramp of each 8-bit difference, in float32 as on a float32 difference image
        self._motion_lut = np.clip((self._levels - c.motion_low) / (c.motion_high - c.motion_low), 0.0, 1.0)
        refs = self.config.reference_colours
        if refs:
            ref = np.asarray(refs, dtype=np.uint8).reshape(-1, 1, 3)
            self._ref_lab = cv2.cvtColor(ref, cv2.COLOR_RGB2LAB).reshape(-1, 3).astype(np.float64)
        else:
            self._ref_lab = None
        self.reset()

    def reset(self) -> None:
        k = self.config.n_slots
        self._prev_grey: np.ndarray | None = None
        self._prev_seg: tuple[np.ndarray, ...] | None = None
        self._bg_lab = np.zeros((0, 3))
        self._static = np.zeros((self.wh, self.ww), dtype=np.int64)
        self._bg_age = np.zeros(0, dtype=np.int64)
        self._next_id = 0
        self.valid = np.zeros(k, dtype=bool)
        self.ids = np.full(k, -1, dtype=np.int64)
        self.bbox = np.zeros((k, 4))
        self.centroid = np.zeros((k, 2))
        self.area = np.zeros(k)
        self.colour = np.zeros((k, 3))
        self.colour0 = np.zeros((k, 3))  # colour when the slot's protoobject was first attended
        self.sal = np.zeros(k)
        self.age = np.zeros(k, dtype=np.int64)
        self.missing = np.zeros(k, dtype=np.int64)
        self._hist = np.zeros((k, self.config.history + 1, 4))  # box edges x0, y0, x1, y1
        self._hist_area = np.zeros((k, self.config.history + 1))
        self._hist_n = np.zeros(k, dtype=np.int64)
        self._ior: list[tuple[np.ndarray, int]] = []  # (centre u, v), frames left
        # forgotten protoobjects: (id, centroid, last colour, first colour, age, frames left)
        self._recall: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, int, int]] = []

    # -- per frame ---------------------------------------------------------------------------
    def _motion(self, frame: np.ndarray) -> np.ndarray:
        """Frame differencing: largest per-channel change of the smoothed colour frame, through the
        float32 ramp from ``motion_low`` to ``motion_high`` (a table over the 256 levels)."""
        if self._prev_grey is None:
            diff = np.zeros(frame.shape[:2], dtype=np.uint8)
        else:
            d0, d1, d2 = cv2.split(cv2.absdiff(frame, self._prev_grey))
            diff = cv2.max(cv2.max(d0, d1), d2)
        self._prev_grey = frame
        return cv2.LUT(diff, self._motion_lut)

    def _colour_bins(self, hsv: np.ndarray) -> np.ndarray:
        """Colour bin (uint8) of every pixel of a smoothed HSV frame: hue bin when chromatic, else
        lightness bin. (Look-up tables on the channels; the same numbers as the integer formulas in
        ``__init__``.)"""
        c = self.config
        chroma = cv2.inRange(hsv, (0, c.min_saturation, c.min_value), (255, 255, 255))
        bins = cv2.LUT(cv2.extractChannel(hsv, 2), self._val_lut)
        cv2.copyTo(cv2.LUT(cv2.extractChannel(hsv, 0), self._hue_lut), chroma, bins)
        return bins

    def _near_background(self, lab: np.ndarray) -> np.ndarray:
        """Pixels of a uint8 Lab image (any shape (..., 3)) within ``mask_background_dist`` of a
        remembered background colour.

        The test is on float32 squared distances summed in channel order; each channel's squared
        distance to a background colour is read from a 256-entry table (``cv2.LUT``), the same
        float32 numbers as computing it on every pixel."""
        lim = self.config.mask_background_dist
        lim2 = np.float32(lim * lim)
        d = self._levels - self._bg_lab.astype(np.float32)[:, :, None]
        tables = d * d  # (n_colours, 3 channels, 256 levels)
        chans = cv2.split(np.ascontiguousarray(lab))
        near = np.zeros(lab.shape[:-1], dtype=bool)
        for sq in tables:  # a few background colours at most
            d2 = cv2.LUT(chans[0], sq[0]) + cv2.LUT(chans[1], sq[1]) + cv2.LUT(chans[2], sq[2])
            near |= d2.reshape(near.shape) < lim2
        return near

    def _near_background_of(self, rgb: np.ndarray, where: np.ndarray) -> np.ndarray:
        """``_near_background`` of the Lab colour of the pixels of a uint8 RGB image where ``where``
        (bool image) is true: (n,) bool in raster order.

        ``cv2.cvtColor`` converts each pixel on its own, so the pixels are gathered (as 4-byte
        RGBA words, one ``np.compress``) and only those are converted to Lab."""
        words = cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA).view(np.uint32).ravel()
        px = np.compress(where.ravel(), words).view(np.uint8).reshape(1, -1, 4)
        if not px.size:
            return np.zeros(0, dtype=bool)
        return self._near_background(cv2.cvtColor(px, cv2.COLOR_RGB2LAB))[0]

    def _segments(self, img: np.ndarray) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray]:
        c = self.config
        if self.ww != self.w:
            img = cv2.resize(img, (self.ww, self.wh), interpolation=cv2.INTER_AREA)
        sm = cv2.blur(img, (c.blur, c.blur)) if c.blur > 1 else img
        lab_id = self._colour_bins(cv2.cvtColor(sm, cv2.COLOR_RGB2HSV))
        if c.background_bin and len(self._bg_lab):
            # pixels of a remembered background colour form their own class, so an object of the
            # table's hue bin (a yellow brick on a brown table) is cut from the table
            near = self._near_background(cv2.cvtColor(sm, cv2.COLOR_RGB2LAB))
            np.putmask(lab_id, near, c.hue_bins + c.value_bins)
        self._lab_id = lab_id
        edge = np.zeros(lab_id.shape, dtype=bool)
        dh = lab_id[:, 1:] != lab_id[:, :-1]
        dv = lab_id[1:, :] != lab_id[:-1, :]
        edge[:, 1:] |= dh
        edge[1:, :] |= dv
        interior = (~edge).astype(np.uint8)
        n, labels, stats, cents = cv2.connectedComponentsWithStats(interior, connectivity=4)
        return labels, n, stats, cents, sm

    def update(self, image: np.ndarray) -> AttentionOutput:
        c = self.config
        k = c.n_slots
        labels, n, stats, cents, sm = self._segments(image)
        motion = self._motion(sm)
        flat = labels.ravel()
        area = stats[:, cv2.CC_STAT_AREA].astype(np.float64)
        total = float(self.wh * self.ww)
        keep = (area >= c.min_area_frac * total) & (area <= c.max_area_frac * total)
        x0, y0 = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
        x1, y1 = x0 + stats[:, cv2.CC_STAT_WIDTH], y0 + stats[:, cv2.CC_STAT_HEIGHT]
        borders = ((x0 <= 1).astype(int) + (y0 <= 1) + (x1 >= self.ww - 1) + (y1 >= self.wh - 1))
        keep &= borders <= c.max_borders
        keep &= np.minimum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]) >= c.min_thickness
        keep[0] = False
        rgb_f = sm.reshape(-1, 3).astype(np.float64)
        safe_area = np.maximum(area, 1.0)
        mean_rgb = np.stack(
            [np.bincount(flat, weights=rgb_f[:, i], minlength=n) for i in range(3)], axis=1
        ) / safe_area[:, None]
        # Lab of each segment's mean colour (8-bit OpenCV scale), not of every pixel
        mean_lab = cv2.cvtColor(np.clip(mean_rgb, 0, 255).astype(np.uint8)[None], cv2.COLOR_RGB2LAB)[0]
        mean_lab = mean_lab.astype(np.float64)
        self._static = np.where(motion > 0.1, 0, self._static + 1)
        static_frac = np.bincount(flat, weights=(self._static >= c.background_static_frames).ravel(),
                                  minlength=n) / safe_area
        wide = ((borders >= 3) | (area > c.max_area_frac * total)) & (static_frac > 0.9)
        keep &= ~self._background(mean_lab, area, wide, total)
        seg_motion = np.bincount(flat, weights=motion.ravel().astype(np.float64), minlength=n) / safe_area
        g = mean_lab.T @ area / total
        colour_contrast = np.clip(np.hypot(mean_lab[:, 1] - g[1], mean_lab[:, 2] - g[2]) / 60.0, 0, 1)
        intensity_contrast = np.clip(np.abs(mean_lab[:, 0] - g[0]) / 100.0, 0, 1)
        if self._ref_lab is not None:
            d = _norm(mean_lab[:, None, :] - self._ref_lab[None], 2).min(axis=1)
            bias = np.exp(-(d / 30.0) ** 2)
        else:
            bias = np.clip(np.hypot(mean_lab[:, 1] - 128.0, mean_lab[:, 2] - 128.0) / 60.0, 0, 1)
        seg_ids = np.flatnonzero(keep)
        edges_all = np.stack([x0, y0, x1, y1], axis=1).astype(np.float64)
        seg_move = np.zeros(n)
        seg_move[seg_ids] = self._segment_motion(edges_all[seg_ids], mean_lab[seg_ids], cents[seg_ids])
        flow = np.maximum(np.clip(seg_motion * 3.0, 0, 1), seg_move)
        static = c.w_colour * colour_contrast + c.w_intensity * intensity_contrast + c.w_bias * bias
        salient = keep & (static >= c.min_static_saliency)
        score = np.where(keep, static + c.w_motion * flow, 0.0)
        seg_move = np.where(salient, seg_move, 0.0)  # V_M: the motion of salient segments only

        seg_box = stats[seg_ids, :4].astype(np.float64)
        seg_cent = cents[seg_ids]
        seg_lab = mean_lab[seg_ids]
        seg_score = score[seg_ids]
        seg_area = area[seg_ids]

        # -- associate slots with segments ------------------------------------------------------
        assigned = np.full(k, -1, dtype=np.int64)  # index into seg_ids
        taken = np.zeros(len(seg_ids), dtype=bool)
        if self.valid.any() and len(seg_ids):
            iou = _box_iou(self.bbox, seg_box)
            dist = _norm(self.centroid[:, None, :] - seg_cent[None], 2) / self._diag
            cdist = _norm(self.colour[:, None, :] - seg_lab[None], 2)
            m = (c.w_match_overlap * iou + c.w_match_position * (1 - dist / c.match_max_dist)
                 + c.w_match_colour * (1 - cdist / c.match_max_colour))
            ok = (dist < c.match_max_dist) & (cdist < c.match_max_colour) & self.valid[:, None]
            m = np.where(ok, m, -np.inf)
            for _ in range(k):
                i, j = divmod(int(np.argmax(m)), m.shape[1])  # row, column of the best match
                if not math.isfinite(m[i, j]):
                    break
                assigned[i] = j
                taken[j] = True
                m[i, :] = -np.inf
                m[:, j] = -np.inf

        # -- update matched, age unmatched ------------------------------------------------------
        self._ior = [(p, t - 1) for p, t in self._ior if t > 1]
        self._recall = [r[:5] + (r[5] - 1,) for r in self._recall if r[5] > 1]
        new = np.zeros(k, dtype=bool)
        restored = np.zeros(k, dtype=bool)
        for i in range(k):
            if not self.valid[i]:
                continue
            j = assigned[i]
            if j >= 0 and np.linalg.norm(seg_lab[j] - self.colour0[i]) > c.match_max_colour:
                # the slot drifted onto something of another colour than it first held: a new one
                self._forget(i)
                self.ids[i] = self._next_id
                self._next_id += 1
                self.age[i] = -1
                self._hist_n[i] = 0
                self.colour0[i] = seg_lab[j]
                new[i] = True
            if j >= 0:
                self._set_slot(i, seg_box[j], seg_cent[j], seg_area[j], seg_lab[j], seg_score[j])
                self.missing[i] = 0
            else:
                self.missing[i] += 1
                if self.missing[i] > c.max_missing:
                    self._ior.append((self.centroid[i].copy(), c.ior_frames))
                    self._forget(i)
                    self.valid[i] = False
                    self.ids[i] = -1
            self.age[i] += 1

        # -- fill free slots / replace weak ones with new salient segments ----------------------
        cand = np.flatnonzero(~taken & (seg_score >= c.min_saliency) & salient[seg_ids])
        if len(cand):
            if self._ior:
                centres = np.stack([p for p, _ in self._ior])
                dd = _norm(seg_cent[cand][:, None, :] - centres[None], 2) / self._diag
                free_of_ior = (dd >= c.match_max_dist).all(axis=1)
                if c.recall_over_ior and self._recall:  # a forgotten protoobject back: not inhibited
                    free_of_ior |= np.array([self._recall_match(seg_cent[j], seg_lab[j]) is not None
                                             for j in cand], dtype=bool)
                cand = cand[free_of_ior]
            if self.valid.any() and len(cand):  # not on an attended protoobject
                inside = _box_iou(seg_box[cand], self.bbox[self.valid]) > 0.2
                cand = cand[~inside.any(axis=1)]
            cand = cand[np.argsort(-seg_score[cand], kind="stable")]
            for j in cand:
                free = np.flatnonzero(~self.valid)
                if len(free):
                    i = int(free[0])
                else:
                    weak = np.where(self.age >= c.min_age, self.sal, np.inf)
                    i = int(np.argmin(weak))
                    if not seg_score[j] > c.replace_margin * weak[i]:
                        break
                    self._ior.append((self.centroid[i].copy(), c.ior_frames))
                    self._forget(i)
                self.valid[i] = True
                self.missing[i] = 0
                self._hist_n[i] = 0
                r = self._recall_match(seg_cent[j], seg_lab[j])
                if r is None:
                    self.ids[i] = self._next_id
                    self._next_id += 1
                    self.age[i] = 0
                    self.colour0[i] = seg_lab[j]
                else:  # a forgotten protoobject is back near its place, of its colour: its history back
                    rec = self._recall.pop(r)
                    self.ids[i] = rec[0]
                    self.age[i] = rec[4]
                    self.colour0[i] = rec[3]
                    restored[i] = True
                new[i] = True
                assigned[i] = j
                self._set_slot(i, seg_box[j], seg_cent[j], seg_area[j], seg_lab[j], seg_score[j])

        # -- O_M per slot -----------------------------------------------------------------------
        p_moving = self._slot_motion(assigned)
        segment = np.where(assigned >= 0, seg_ids[np.maximum(assigned, 0)] if len(seg_ids) else 0, 0)
        segment = np.where(self.valid, segment, 0)
        full = labels if self.ww == self.w else cv2.resize(
            labels, (self.w, self.h), interpolation=cv2.INTER_NEAREST)
        sal_work = np.clip(score, 0.0, 1.0).astype(np.float32).take(labels)  # take: a faster gather
        saliency = sal_work if self.ww == self.w else cv2.resize(
            sal_work, (self.w, self.h), interpolation=cv2.INTER_NEAREST)
        if c.refine_masks and self.ww != self.w:
            full = self._refine(image, full, segment[segment > 0], stats, n)
        # (a Python int compares with the int32 labels as int32, without a cast of the image)
        masks = [full == int(segment[i]) if (self.valid[i] and segment[i] > 0) else np.zeros((0, 0), bool)
                 for i in range(k)]
        sx, sy = self._to_full
        scale4 = np.array([sx, sy, sx, sy])
        return AttentionOutput(
            saliency=saliency, motion=motion, labels=full, labels_work=labels, segment_moving=seg_move,
            valid=self.valid.copy(), ids=self.ids.copy(), new=new, segment=segment,
            bbox=self.bbox * scale4, centroid=self.centroid * scale4[:2], area=self.area * sx * sy,
            colour=self.colour.copy(), slot_saliency=self.sal.copy(), p_moving=p_moving, age=self.age.copy(),
            masks=masks, restored=restored,
        )

    def _refine(self, image: np.ndarray, full: np.ndarray, ids: np.ndarray, stats: np.ndarray,
                n: int) -> np.ndarray:
        """Full-resolution labels of the attended segments ``ids`` (0 elsewhere), from the
        nearest-neighbour upsampled working labels ``full``.

        The upsampled labels bleed one working pixel into the background around each segment; only
        the full-resolution pixels of their segment's own colour bin that are not of a remembered
        background colour are kept (a table pixel of the red box's hue bin is table). A pixel's
        fate depends on itself, its label and its blur neighbourhood only, so the work is done on
        the box around the attended segments (working boxes from ``stats``, grown by a pixel of
        rounding and by the blur radius read around it) and gives the numbers of the whole image."""
        c = self.config
        out = np.zeros((self.h, self.w), dtype=np.int32)
        if not len(ids):
            return out
        sx, sy = self._to_full
        box = stats[ids]
        bx0, by0 = box[:, :2].min(axis=0).tolist()
        bx1, by1 = (box[:, :2] + box[:, 2:4]).max(axis=0).tolist()
        x0, y0 = max(math.floor(bx0 * sx) - 1, 0), max(math.floor(by0 * sy) - 1, 0)
        x1, y1 = min(math.ceil(bx1 * sx) + 1, self.w), min(math.ceil(by1 * sy) + 1, self.h)
        lut = np.zeros(n, dtype=np.int32)
        lut[ids] = ids
        crop = lut.take(full[y0:y1, x0:x1])  # attended labels only
        if c.blur > 1:
            r = c.blur // 2  # the box filter reads at most this far on each side
            px0, py0 = max(x0 - r, 0), max(y0 - r, 0)
            sm = cv2.blur(image[py0 : min(y1 + r, self.h), px0 : min(x1 + r, self.w)], (c.blur, c.blur))
            sm = sm[y0 - py0 : y1 - py0, x0 - px0 : x1 - px0]
        else:
            sm = image[y0:y1, x0:x1]
        # a segment's pixels share one colour bin: its bin upsampled is the label's bin
        seg_bin = cv2.resize(self._lab_id, (self.w, self.h), interpolation=cv2.INTER_NEAREST)[y0:y1, x0:x1]
        keep = (self._colour_bins(cv2.cvtColor(sm, cv2.COLOR_RGB2HSV)) == seg_bin) & (crop > 0)
        if len(self._bg_lab):
            keep[keep] = ~self._near_background_of(sm, keep)
        out[y0:y1, x0:x1] = crop * keep  # label where kept, else 0
        return out

    def _forget(self, i: int) -> None:
        """Remember slot ``i``'s protoobject for ``recall_frames`` frames after it leaves memory."""
        c = self.config
        if c.recall_frames > 0 and self.ids[i] >= 0:
            self._recall.append((int(self.ids[i]), self.centroid[i].copy(), self.colour[i].copy(),
                                 self.colour0[i].copy(), int(self.age[i]), c.recall_frames))

    def _recall_match(self, cent: np.ndarray, lab: np.ndarray) -> int | None:
        """Index of the nearest remembered protoobject within ``recall_dist`` and of the same colour."""
        c = self.config
        best, best_d = None, np.inf
        for n, (_, rc, col, col0, _, _) in enumerate(self._recall):
            d = float(np.linalg.norm(cent - rc)) / self._diag
            cd = min(float(np.linalg.norm(lab - col)), float(np.linalg.norm(lab - col0)))
            if d < c.recall_dist and cd < c.match_max_colour and d < best_d:
                best, best_d = n, d
        return best

    def _set_slot(self, i: int, box: np.ndarray, cent: np.ndarray, area: float, lab: np.ndarray,
                  score: float) -> None:
        self.bbox[i] = box
        self.centroid[i] = cent
        self.area[i] = area
        self.colour[i] = lab
        self.sal[i] = score
        self._hist[i, 1:] = self._hist[i, :-1].copy()
        self._hist[i, 0] = (box[0], box[1], box[0] + box[2], box[1] + box[3])
        self._hist_area[i, 1:] = self._hist_area[i, :-1].copy()
        self._hist_area[i, 0] = area
        self._hist_n[i] += 1

    def _background(self, mean_lab: np.ndarray, area: np.ndarray, wide: np.ndarray, total: float) -> np.ndarray:
        """Segments of a remembered background colour (bool per label).

        The colours of the large segments that span the image (three or more borders, or larger than
        ``max_area_frac``: table, wall) and have not changed for ``background_static_frames``
        frames are remembered for ``background_memory`` frames; a segment within
        ``background_colour_dist`` of one is a piece of that background that the arm cut off, not a
        protoobject. (A large segment that moves now and then is the arm, not background.)"""
        c = self.config
        big = np.flatnonzero(wide & (area >= c.background_min_frac * total))
        big = big[big > 0]
        self._bg_age += 1
        for j in big:  # a few segments per frame at most
            if len(self._bg_lab):
                d = _norm(self._bg_lab - mean_lab[j], 1)
                i = int(np.argmin(d))
                if d[i] < c.background_colour_dist:
                    self._bg_lab[i] = 0.9 * self._bg_lab[i] + 0.1 * mean_lab[j]
                    self._bg_age[i] = 0
                    continue
            self._bg_lab = np.vstack([self._bg_lab, mean_lab[j]])
            self._bg_age = np.append(self._bg_age, 0)
        alive = self._bg_age <= c.background_memory
        self._bg_lab, self._bg_age = self._bg_lab[alive], self._bg_age[alive]
        if not len(self._bg_lab):
            return np.zeros(len(area), dtype=bool)
        d = _norm(mean_lab[:, None, :] - self._bg_lab[None], 2).min(axis=1)
        return d < c.background_colour_dist

    def _slot_motion(self, assigned: np.ndarray) -> np.ndarray:
        """P(O_M): soft ramp of the rigid translation (``rigid_shift``) of each slot's box over
        ``history`` frames; 0.5 (unknown) when its area changed by more than ``max_area_ratio`` over
        that time (partly occluded, or merged with / split from a neighbour)."""
        c = self.config
        n = np.minimum(self._hist_n, c.history + 1)
        idx = np.maximum(n - 1, 0)
        rows = np.arange(c.n_slots)
        disp = rigid_shift(self._hist[:, 0], self._hist[rows, idx], self.ww, self.wh,
                           c.border_one_edge) / self._px_scale
        ramp = np.clip((disp - c.move_low) / (c.move_high - c.move_low), 0.0, 1.0)
        if c.max_area_ratio < np.inf:  # (off by default: no ratio exceeds infinity)
            a0, a1 = self._hist_area[:, 0], self._hist_area[rows, idx]
            ratio = np.maximum(a0, a1) / np.maximum(np.minimum(a0, a1), 1.0)
            ramp = np.where(ratio > c.max_area_ratio, 0.5, ramp)  # occluded / merged: motion unknown
        seen = self.valid & (assigned >= 0) & (n >= 2)
        self.last_displacement = np.where(seen, disp, 0.0)
        return np.where(seen, ramp, 0.0)

    def _segment_motion(self, edges: np.ndarray, lab: np.ndarray, cent: np.ndarray) -> np.ndarray:
        """Rigid shift of every kept segment over two frames, each matched to its nearest previous
        segment of similar colour (pixels at 160 wide); 0 for segments with no match."""
        c = self.config
        m = len(edges)
        disp = np.zeros(m)
        past = edges.copy()
        if self._prev_seg is not None and m and len(self._prev_seg[0]):
            p_edges, p_past, p_lab, p_cent = self._prev_seg
            dist = _norm(cent[:, None, :] - p_cent[None], 2) / self._diag
            cdist = _norm(lab[:, None, :] - p_lab[None], 2)
            cost = dist / c.match_max_dist + cdist / c.match_max_colour
            cost = np.where((dist < c.match_max_dist) & (cdist < c.match_max_colour), cost, np.inf)
            j = np.argmin(cost, axis=1)
            ok = np.isfinite(cost.min(axis=1))  # the cost at j
            past = np.where(ok[:, None], p_edges[j], edges)
            two_ago = np.where(ok[:, None], p_past[j], edges)
            disp = np.where(ok, rigid_shift(edges, two_ago, self.ww, self.wh, c.border_one_edge), 0.0)
            disp = disp / self._px_scale
        self._prev_seg = (edges, past, lab, cent)
        return np.clip((disp - c.segment_move_low) / (c.segment_move_high - c.segment_move_low), 0.0, 1.0)


def rigid_shift(now: np.ndarray, past: np.ndarray, width: float, height: float,
                one_edge: bool = True) -> np.ndarray:
    """Rigid translation (pixels) of boxes given as edges (x0, y0, x1, y1), (n, 4) each.

    An edge counts only if it is off the image border in both frames; the translation along an
    axis is the smaller shift of its two edges when both move the same way (0 when they disagree,
    as when the arm covers or uncovers one side of a still object), or, with ``one_edge``, the one
    valid edge's shift (a region cut by the image border cannot be told from background that the
    arm covers or uncovers, so ``one_edge=False`` leaves such an axis at 0)."""
    # an edge is on the border when it is there in either frame: the lower edges' smaller value,
    # the upper edges' larger one
    ok_lo = np.minimum(now[:, :2], past[:, :2]) > 1.0  # x0, y0 off the border in both frames
    ok_hi = np.maximum(now[:, 2:], past[:, 2:]) < np.array([width - 1.0, height - 1.0])  # x1, y1
    d = now - past
    d_lo, d_hi = d[:, :2], d[:, 2:]  # both axes at once: columns x, y
    sign_lo = np.sign(d_lo)
    two = np.where(sign_lo == np.sign(d_hi), sign_lo * np.minimum(np.abs(d_lo), np.abs(d_hi)), 0.0)
    one = np.where(ok_lo, d_lo, np.where(ok_hi, d_hi, 0.0)) if one_edge else 0.0
    shift_xy = np.where(ok_lo & ok_hi, two, one)
    return np.hypot(shift_xy[:, 0], shift_xy[:, 1])


def _norm(x: np.ndarray, axis: int) -> np.ndarray:
    """``np.linalg.norm(x, axis=axis)`` of a real float array without its argument handling: the
    same square root of the same sum of squares (numpy's own code for this case)."""
    return np.sqrt(np.add.reduce(x * x, axis=axis))


def _box_iou(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """IoU of boxes (x, y, w, h): a (n, 4), b (m, 4) -> (n, m)."""
    ax0, ay0 = a[:, 0:1], a[:, 1:2]
    ax1, ay1 = ax0 + a[:, 2:3], ay0 + a[:, 3:4]
    bx0, by0 = b[None, :, 0], b[None, :, 1]
    bx1, by1 = bx0 + b[None, :, 2], by0 + b[None, :, 3]
    iw = np.maximum(np.minimum(ax1, bx1) - np.maximum(ax0, bx0), 0)  # what np.clip(x, 0, None) calls
    ih = np.maximum(np.minimum(ay1, by1) - np.maximum(ay0, by0), 0)
    inter = iw * ih
    union = a[:, 2:3] * a[:, 3:4] + b[None, :, 2] * b[None, :, 3] - inter
    return inter / np.maximum(union, 1e-9)
