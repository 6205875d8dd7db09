"""Section III-B: bottom-up segments, saliency, frame-difference motion and protoobject masks.

Per frame, on the whole image at once (numpy / OpenCV, no per-pixel Python), at a working
resolution of ``work_width`` pixels across (the image is area-averaged down; masks and the saliency
map are returned at full resolution by ``attention.py``):

1. **Segments.** The image is smoothed, each pixel is labelled by colour (hue bin when saturated,
   intensity bin otherwise) and the connected regions of equal label are the segments (pixels on a
   label boundary belong to none). Inside one colour bin, a step of saturation or hue between
   neighbours that parts two regions of the bin is a boundary too (``saturation_edge``, ``hue_edge``:
   two touching objects of one hue bin). A region that the hue bins shatter (a hue on a bin edge:
   its pixels alternate between two bins) and that bins offset by half a bin keep whole takes its
   offset bin (``offset_hue_bins``). Segments smaller than ``min_area_frac`` or larger than
   ``max_area_frac`` of the image, or touching more than ``max_borders`` image borders (table,
   floor), are background and dropped; so are the pieces of a static background (table, wall) the
   arm cuts off (segments within ``background_colour_dist`` of a remembered background colour). A
   segment without an inner pixel next to a kept one with inner pixels is taken for that object's
   fringe of mixed pixels and dropped (``fringe_reach``).
2. **Saliency** of each segment: a weighted sum of colour contrast (chroma distance to the image
   mean, or to the segment's own surround when that is larger, ``surround``), intensity contrast
   (lightness distance, idem), colour bias (similarity to
   reference colours, or chroma when none are given) and optical flow (mean frame-difference motion
   under the segment, from low-resolution frame differencing, and the segment's two-frame rigid
   shift). The pixel saliency map is each segment's score on its pixels, in [0, 1].
3. **Masks** at full resolution keep only the pixels of a segment's own colour bin that are not of a
   remembered background colour (``refine_masks``), in the blurred image or in the pixel's own colour
   (``refine_own_colour``: the blur tints the table's pixels beside an object); a mask that would keep less than
   ``refine_min_kept`` of its upsampled pixels keeps them all (refining trims, it never erases).

Beyond the paper, with a depth image (``elevation`` > 0): a pixel nearer to the camera than the
support plane (the table) by ``elevation`` of the plane's depth *stands* on it (an object, the arm).
The outline of what stands is a segment boundary, as a colour bin's is; a standing pixel is never of
the background class nor dropped from a mask as a background colour, a segment that mostly stands is not a piece of the background, and a segment's height contrast (its
standing share less its surround's) adds ``w_elevation`` times itself to its saliency: an object
coloured like the table (a tan box on the tan table) is cut from it by its height, as a printed
sticker, flat on the table, is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from .attention_config import AttentionConfig
from .jit import kernel

__all__ = ["Segmentation", "Segments", "rigid_shift", "norm_rows", "support_plane"]


@dataclass
class Segments:
    """One frame's segments at the working resolution (per-label arrays have one entry per label)."""

    labels: np.ndarray  # (h, w) int32 segment label per working pixel (0: none)
    n: int  # number of labels
    stats: np.ndarray  # (n, 5) OpenCV component stats (left, top, width, height, area)
    motion: np.ndarray  # (h, w) float32 frame-difference motion in [0, 1]
    score: np.ndarray  # (n,) saliency of every label (0 when dropped)
    segment_moving: np.ndarray  # (n,) two-frame rigid shift of every salient segment in [0, 1]
    ids: np.ndarray  # (m,) labels of the kept segments
    salient: np.ndarray  # (m,) bool, kept segment salient by contrast and colour bias alone
    box: np.ndarray  # (m, 4) float x, y, w, h working pixels
    centroid: np.ndarray  # (m, 2) float u, v working pixels
    lab: np.ndarray  # (m, 3) float mean Lab colour
    seg_score: np.ndarray  # (m,) saliency of the kept segments
    area: np.ndarray  # (m,) float working pixels


class Segmentation:
    """Colour segments, saliency and the background memory on (H, W, 3) uint8 frames."""

    def __init__(self, image_shape: tuple[int, int], config: AttentionConfig | None = None) -> None:
        self.config = config or AttentionConfig()
        self.h, self.w = int(image_shape[0]), int(image_shape[1])
        self.ww = min(self.w, self.config.work_width)
        self.wh = max(1, int(round(self.h * self.ww / self.w)))
        self.to_full = (self.w / self.ww, self.h / self.wh)
        self.diag = float(np.hypot(self.wh, self.ww))
        self.px_scale = self.ww / 160.0
        c = self.config
        levels = np.arange(256, dtype=np.int64)  # hue is 0-179 in 8-bit HSV
        self._hue_lut = np.clip((levels * c.hue_bins) // 180, 0, 255).astype(np.uint8)
        self._val_lut = np.clip(c.hue_bins + (levels * c.value_bins) // 256, 0, 255).astype(np.uint8)
        # hue bins offset by half a bin, coded after the background class: a hue on an edge of the
        # bins above lies in the middle of one of these (``offset_hue_bins``)
        self._offset_code = c.hue_bins + c.value_bins + 1
        half = (2 * levels * c.hue_bins + 180) // 360 % c.hue_bins
        self._offset_lut = np.clip(self._offset_code + half, 0, 255).astype(np.uint8)
        self._levels = np.arange(256, dtype=np.float32)  # 8-bit levels, for the background tables
        self._near_lim2 = np.float32(c.mask_background_dist * c.mask_background_dist)
        # frame-difference ramp of each 8-bit difference, in float32 as on a float32 difference image
        self._motion_lut = np.clip((self._levels - c.motion_low) / (c.motion_high - c.motion_low), 0.0, 1.0)
        refs = self.config.reference_colours
        if refs:
            ref = np.asarray(refs, dtype=np.uint8).reshape(-1, 1, 3)
            self._ref_lab: np.ndarray | None = cv2.cvtColor(ref, cv2.COLOR_RGB2LAB).reshape(-1, 3).astype(np.float64)
        else:
            self._ref_lab = None
        self.reset()

    def reset(self) -> None:
        """Forget the previous frame, the segments' motion and the background colours."""
        self._prev_grey: np.ndarray | None = None
        self._prev_seg: tuple[np.ndarray, ...] | None = None
        self._bg_lab = np.zeros((0, 3))
        # the `_bg_lab` array that `_tables` (`_near_background`) are of: `_background` replaces `_bg_lab`
        # with a new array every frame, after its in-place updates
        self._tables_of: np.ndarray | None = None
        self._tables = np.zeros((0, 3, 256), dtype=np.float32)
        self._static = np.zeros((self.wh, self.ww), dtype=np.int64)
        self._bg_age = np.zeros(0, dtype=np.int64)
        self._lab_id = np.zeros((self.wh, self.ww), dtype=np.uint8)
        self._plane: np.ndarray | None = None  # the support plane's inverse depth, (wh, ww) float32
        self._plane_coef = np.zeros(3)  # 1/z = a u + b v + c in working pixels (centres)
        self._plane_age = 0
        self._depth: np.ndarray | None = None  # this frame's depth (m), full resolution
        #: this frame's standing working pixels (bool, ``elevation``), or None without a depth image
        self.standing: np.ndarray | None = None
        #: the last frame area-averaged to the working resolution (uint8 RGB, before the blur)
        self.work_image = np.zeros((self.wh, self.ww, 3), dtype=np.uint8)

    # -- pixels --------------------------------------------------------------------------------
    def _motion(self, frame: np.ndarray) -> np.ndarray:
        """Frame differencing: largest per-channel change of the smoothed colour frame, through the
        float32 ramp from ``motion_low`` to ``motion_high`` (a table over the 256 levels)."""
        diff: np.ndarray
        if self._prev_grey is None:
            diff = np.zeros(frame.shape[:2], dtype=np.uint8)
        else:
            d0, d1, d2 = cv2.split(cv2.absdiff(frame, self._prev_grey))
            diff = cv2.max(cv2.max(d0, d1), d2)
        self._prev_grey = frame
        return cv2.LUT(diff, self._motion_lut)

    def _colour_bins(self, hsv: np.ndarray, offset: bool = False) -> np.ndarray:
        """Colour bin (uint8) of every pixel of a smoothed HSV frame: hue bin when chromatic (with
        ``offset``, of the bins offset by half a bin), else lightness bin. (Look-up tables on the
        channels; the same numbers as the integer formulas in ``__init__``.)"""
        c = self.config
        hue_lut = self._offset_lut if offset else self._hue_lut
        return _colour_bins(hsv, hue_lut, self._val_lut, c.min_saturation, c.min_value)

    def _near_background(self, lab: np.ndarray) -> np.ndarray:
        """Pixels of a uint8 Lab image (any shape (..., 3)) within ``mask_background_dist`` of a
        remembered background colour.

        The test is on float32 squared distances summed in channel order; each channel's squared
        distance to a background colour is read from a 256-entry table, the same float32 numbers as
        computing it on every pixel."""
        flat = np.ascontiguousarray(lab).reshape(-1, 3)
        return _near_colours(flat, self._background_tables(), self._near_lim2).reshape(lab.shape[:-1])

    def _background_tables(self) -> np.ndarray:
        """(n_colours, 3, 256) float32: each channel's squared distance per 8-bit level to each remembered
        background colour (made once per colour set)."""
        if self._tables_of is not self._bg_lab:
            d = self._levels - self._bg_lab.astype(np.float32)[:, :, None]
            self._tables_of, self._tables = self._bg_lab, d * d
        return self._tables

    @staticmethod
    def _gather(rgb: np.ndarray, where: np.ndarray) -> np.ndarray:
        """The pixels of a uint8 RGB image where ``where`` (bool image) is true, in raster order, as
        (n,) 4-byte RGBA words (one ``np.compress``); ``_pixels`` shows them as an image."""
        return np.compress(where.ravel(), cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA).view(np.uint32).ravel())

    @staticmethod
    def _pixels(words: np.ndarray) -> np.ndarray:
        """(1, n, 4) uint8 RGBA image of n gathered words (``cv2.cvtColor`` reads RGB and ignores A)."""
        return words.view(np.uint8).reshape(1, -1, 4)

    def _near_background_words(self, words: np.ndarray) -> np.ndarray:
        """``_near_background`` of the Lab colour of n gathered RGBA words (``_gather``): (n,) bool."""
        if not words.size:
            return np.zeros(0, dtype=bool)
        return self._near_background(cv2.cvtColor(self._pixels(words), cv2.COLOR_RGB2LAB))[0]

    def _components(
        self, img: np.ndarray, standing: np.ndarray | None = None
    ) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray]:
        """Connected regions of equal colour bin: labels, count, stats, centroids, smoothed image
        (``standing`` pixels are never of the background class)."""
        c = self.config
        if self.ww != self.w:
            img = cv2.resize(img, (self.ww, self.wh), interpolation=cv2.INTER_AREA)
        self.work_image = img
        sm = cv2.blur(img, (c.blur, c.blur)) if c.blur > 1 else img
        hsv = cv2.cvtColor(sm, cv2.COLOR_RGB2HSV)
        lab_id = self._colour_bins(hsv)
        if c.background_bin and len(self._bg_lab):
            # pixels of a remembered background colour form their own class, so an object of the
            # table's hue bin (a yellow brick on a brown table) is cut from the table
            near = self._near_background(cv2.cvtColor(sm, cv2.COLOR_RGB2LAB))
            if standing is not None:
                near &= ~standing
            np.putmask(lab_id, near, c.hue_bins + c.value_bins)
        chromatic = lab_id < c.hue_bins
        n, labels, stats, cents = self._regions(hsv, lab_id, chromatic, standing)
        if c.offset_hue_bins:
            offset = self._offset_regions(hsv, lab_id, chromatic, labels, stats)
            if offset is not None:
                lab_id = offset
                n, labels, stats, cents = self._regions(hsv, lab_id, chromatic, standing)
        self._lab_id = lab_id
        return labels, n, stats, cents, sm

    def _regions(
        self, hsv: np.ndarray, lab_id: np.ndarray, chromatic: np.ndarray, standing: np.ndarray | None = None
    ) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
        """Connected regions of equal colour bin off the steps inside a bin (and, with ``standing``, off
        the outline of what stands: a box of the table's colour is cut from the table before the table
        is a remembered background colour): count, labels, stats, centroids."""
        c = self.config
        edge = _region_edges(lab_id, _NO_PIXELS if standing is None else standing)
        if c.saturation_edge or c.hue_edge:
            edge |= self._chroma_cut(hsv, chromatic, edge)
        n, labels, stats, cents = cv2.connectedComponentsWithStats((~edge).astype(np.uint8), connectivity=4)
        return n, labels, stats, cents

    def _offset_regions(
        self, hsv: np.ndarray, lab_id: np.ndarray, chromatic: np.ndarray, labels: np.ndarray, stats: np.ndarray
    ) -> np.ndarray | None:
        """Colour bins with the regions that the hue bins shatter recoded in the offset bins, or None.

        An object whose hue lies on a bin edge (teal, HSV hue 88-92 against the edge at 90, proc-train-105
        and -119) has pixels that alternate between two bins: nearly every pixel is an edge and the rest
        are pieces under ``min_area_frac``, so the object is lost. In the bins offset by half a bin the
        same hue lies mid-bin. A region of one offset bin that is at least ``min_area_frac``, has an inner
        pixel (a rim of mixed pixels along an outline has none) and of which most pixels are chromatic
        pixels the first bins shatter (on an edge or in a piece under ``min_area_frac``) takes its offset
        bin. Every other pixel keeps its bin, so an object inside a bin is segmented as before."""
        min_area = self.config.min_area_frac * self.wh * self.ww
        small = stats[:, cv2.CC_STAT_AREA] < min_area
        small[0] = True  # label 0: the edges
        shattered = chromatic & small[labels]
        if np.count_nonzero(shattered) < min_area:
            return None
        # the chromatic pixels' offset bins; the background class and the lightness bins stay
        offset = np.where(chromatic, cv2.LUT(cv2.extractChannel(hsv, 0), self._offset_lut), lab_id)
        inside = ~self._edges(offset) & chromatic
        m, regions, region_stats, _ = cv2.connectedComponentsWithStats(inside.view(np.uint8), connectivity=4)
        area = region_stats[:, cv2.CC_STAT_AREA]
        share = np.bincount(regions.ravel(), weights=shattered.ravel(), minlength=m)
        take = (area >= min_area) & (2 * share > area) & _with_inner_pixel(regions, m)
        take[0] = False
        if not take.any():
            return None
        return np.where(take[regions], offset, lab_id)

    @staticmethod
    def _edges(img: np.ndarray, lim: int = 0, period: int = 0) -> np.ndarray:
        """Pixels that differ by more than ``lim`` from their left or upper neighbour (uint8 image; with a
        ``period``, the values are angles: 0 is next to ``period - 1``)."""
        return _edges(img, lim, period)

    def _chroma_cut(self, hsv: np.ndarray, chromatic: np.ndarray, edge: np.ndarray) -> np.ndarray:
        """Pixels of a step of saturation or hue that part two regions of one segment (bool image).

        Two touching objects of one hue bin (an orange box pushed against a brown post, proc-train-22, or
        against a red one, -38) form one segment. They differ in saturation or in hue, both of which a
        change of light leaves as they are (the lit and the shaded face of one box keep them). A step is
        a pixel whose saturation differs from its left or upper neighbour's by more than
        ``saturation_edge``, or whose hue (chromatic pixels, hue an angle) by more than ``hue_edge``. A
        segment's pixels off the steps form its cores; a step pixel within two pixels of two cores of its
        own segment (each at least ``min_area_frac`` of the image) is a cut. A step pixel beside one core
        only (the blurred rim where an object meets the table, which is another segment) is not, so an
        object alone loses no pixel to the rule."""
        c = self.config
        step = _chroma_steps(hsv, chromatic, edge, c.saturation_edge, c.hue_edge)
        if not step.any():
            return step
        _, segs = cv2.connectedComponents((~edge).astype(np.uint8), connectivity=4)
        n, cores = cv2.connectedComponents((~(edge | step)).astype(np.uint8), connectivity=4)
        big = np.bincount(cores.ravel(), minlength=n) >= c.min_area_frac * self.wh * self.ww  # the cores' areas
        big[0] = False
        core_seg = np.zeros(n, dtype=np.int64)
        core_seg[cores.ravel()] = segs.ravel()  # a core lies in one segment
        split = np.flatnonzero(np.bincount(core_seg[big], minlength=int(segs.max()) + 1) >= 2)
        cut = np.zeros(step.shape, dtype=bool)
        kernel = np.ones((5, 5), np.uint8)
        for s in split:  # the few segments with two cores or more
            inside = segs == s
            own = inside & big[cores]
            f = np.where(own, cores, 0).astype(np.float32)
            hi = cv2.dilate(f, kernel)  # the largest and the smallest core id within two pixels
            lo = cv2.erode(np.where(own, f, np.float32(np.inf)), kernel)
            cut |= step & inside & (lo < hi)
        return cut

    # -- depth ---------------------------------------------------------------------------------
    def _standing(self, depth: np.ndarray | None) -> np.ndarray | None:
        """(wh, ww) bool: the working pixels nearer than the support plane by ``elevation`` of its depth,
        or None without a depth image (or with ``elevation`` 0).

        Seen by a pinhole camera, a plane's inverse depth is affine in the pixel coordinates, so the
        support plane is fitted to the working image's inverse depth (area-averaged) as 1/z = a u + b v + c
        (`support_plane`, pixels within half of ``elevation`` on it; the last plane is a candidate), once
        every ``elevation_refit`` frames (the camera is fixed on the head). A
        pixel stands when 1/z exceeds the plane's by more than ``elevation`` of it; a pixel of unknown
        depth (NaN) or beyond the plane's horizon does not."""
        c = self.config
        self._depth = depth
        if depth is None or c.elevation <= 0:
            return None
        inv = np.float32(1.0) / depth
        if inv.shape != (self.wh, self.ww):
            inv = cv2.resize(inv, (self.ww, self.wh), interpolation=cv2.INTER_AREA)
        if self._plane is None or self._plane_age >= c.elevation_refit:
            previous = self._plane_coef if self._plane is not None else None
            self._plane_coef = support_plane(inv, 0.5 * c.elevation, previous)
            a, b, k = self._plane_coef
            u = np.arange(self.ww, dtype=np.float64)
            v = np.arange(self.wh, dtype=np.float64)[:, None]
            self._plane = (a * u + b * v + k).astype(np.float32)
            self._plane_age = 0
        self._plane_age += 1
        plane = self._plane
        return (inv > plane * np.float32(1.0 + c.elevation)) & (plane > 0)

    def _standing_full(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray | None:
        """`_standing` at full resolution on a box (bool), from this frame's depth and support plane."""
        if self._depth is None or self.standing is None:
            return None
        a, b, k = self._plane_coef
        sx, sy = self.ww / self.w, self.wh / self.h  # a full pixel's centre in working pixels
        u = (np.arange(x0, x1, dtype=np.float64) + 0.5) * sx - 0.5
        v = ((np.arange(y0, y1, dtype=np.float64) + 0.5) * sy - 0.5)[:, None]
        plane = (a * u + b * v + k).astype(np.float32)
        inv = np.float32(1.0) / self._depth[y0:y1, x0:x1]
        return (inv > plane * np.float32(1.0 + self.config.elevation)) & (plane > 0)

    # -- segments ------------------------------------------------------------------------------
    def update(self, image: np.ndarray, depth: np.ndarray | None = None) -> Segments:
        """Segment one frame (and its ``depth``, metres, when given), score every segment and update
        the background memory."""
        c = self.config
        self.standing = standing = self._standing(depth)
        labels, n, stats, cents, sm = self._components(image, standing)
        motion = self._motion(sm)
        area = stats[:, cv2.CC_STAT_AREA].astype(np.float64)
        total = float(self.wh * self.ww)
        keep, borders = self._size_filter(stats, area, total)
        safe_area = np.maximum(area, 1.0)
        # per label, in one pass: the colour sums, the pixels static long enough, standing, and the motion
        sums = _label_sums(
            labels,
            n,
            sm,
            motion,
            _STILL,
            self._static,
            c.background_static_frames,
            _NO_PIXELS if standing is None else standing,
        )
        mean_rgb = sums[:, :3] / safe_area[:, None]
        mean_lab = self._to_lab(mean_rgb)
        static_frac = sums[:, 3] / safe_area
        wide = ((borders >= 3) | (area > c.max_area_frac * total)) & (static_frac > 0.9)
        background = self._background(mean_lab, area, wide, total)
        stand = None if standing is None else sums[:, 4] / safe_area
        if stand is not None:
            background &= stand <= 0.5  # a segment that mostly stands on the table is not a piece of it
        keep &= ~background
        keep &= ~self._fringes(labels, n, keep)
        seg_motion = sums[:, 5] / safe_area
        static = self._static_saliency(mean_lab, area, total, self._surround_lab(sm, stats, mean_rgb, area))
        if standing is not None and stand is not None:
            static = static + c.w_elevation * self._height_contrast(standing, stats, stand, area)
        seg_ids = np.flatnonzero(keep)
        edges_all = np.empty((n, 4))  # x0, y0, x1, y1 from (left, top, width, height), filled (not np.stack-ed)
        edges_all[:, :2] = stats[:, :2]
        edges_all[:, 2:] = stats[:, :2] + stats[:, 2:4]
        seg_move = np.zeros(n)
        seg_move[seg_ids] = self._segment_motion(edges_all[seg_ids], mean_lab[seg_ids], cents[seg_ids])
        flow = np.maximum((seg_motion * 3.0).clip(0, 1), seg_move)
        salient = keep & (static >= c.min_static_saliency)
        score = np.where(keep, static + c.w_motion * flow, 0.0)
        seg_move = np.where(salient, seg_move, 0.0)  # V_M: the motion of salient segments only
        return Segments(
            labels=labels,
            n=n,
            stats=stats,
            motion=motion,
            score=score,
            segment_moving=seg_move,
            ids=seg_ids,
            salient=salient[seg_ids],
            box=stats[seg_ids, :4].astype(np.float64),
            centroid=cents[seg_ids],
            lab=mean_lab[seg_ids],
            seg_score=score[seg_ids],
            area=area[seg_ids],
        )

    def _size_filter(self, stats: np.ndarray, area: np.ndarray, total: float) -> tuple[np.ndarray, np.ndarray]:
        """Segments of an object's size, off most image borders and thick enough; and border counts."""
        c = self.config
        keep = (area >= c.min_area_frac * total) & (area <= c.max_area_frac * total)
        x0, y0 = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
        x1, y1 = x0 + stats[:, cv2.CC_STAT_WIDTH], y0 + stats[:, cv2.CC_STAT_HEIGHT]
        borders = (x0 <= 1).astype(int) + (y0 <= 1) + (x1 >= self.ww - 1) + (y1 >= self.wh - 1)
        keep &= borders <= c.max_borders
        keep &= np.minimum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]) >= c.min_thickness
        keep[0] = False
        return keep, borders

    def _fringes(self, labels: np.ndarray, n: int, keep: np.ndarray) -> np.ndarray:
        """(n,) bool: kept segments that are taken for another kept segment's fringe. Along an object's
        outline the camera mixes its colour with the table's; the mixed pixels fall in a third colour bin
        and form a segment one or two pixels wide around the object, which moves when it is pushed (and
        reads displaced on the table). Such a segment has no inner pixel (none whose four neighbours all
        carry its label) and lies within ``fringe_reach`` of a kept segment that has one. A thin segment
        alone (a grey object's shaded side, whose top is dropped as the arm's colour) is kept; a thin
        sliver of another object right beside one is lost with the fringes (docs/METHOD.md)."""
        reach = self.config.fringe_reach
        out = np.zeros(n, dtype=bool)
        if reach <= 0 or n < 2:
            return out
        thick = _with_inner_pixel(labels, n)
        thin = keep & ~thick
        thin[0] = False
        solid = keep & thick
        if not thin.any() or not solid.any():
            return out
        kernel = np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)
        near = cv2.dilate(solid.take(labels).view(np.uint8), kernel).view(bool)
        return thin & (np.bincount(labels[near], minlength=n) > 0)

    @staticmethod
    def _to_lab(rgb: np.ndarray) -> np.ndarray:
        """Lab (8-bit OpenCV scale, float) of (n, 3) RGB colours: of each segment's mean colour, not of
        every pixel."""
        lab = cv2.cvtColor(rgb.clip(0, 255).astype(np.uint8)[None], cv2.COLOR_RGB2LAB)[0]
        return lab.astype(np.float64)

    def _surround_sums(self, img: np.ndarray, stats: np.ndarray, area: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Each segment's surround (``surround`` > 0): the sums of ``img`` (uint8, (h, w) or (h, w, 3)) over
        its bounding box grown by ``surround`` times its width and height on each side (at least two
        working pixels, clipped to the image), and the count of that box's pixels that are not the
        segment's. From one integral image (exact: 80 x 60 x 255 fits int32), the boxes' corners only."""
        frac = self.config.surround
        ii = cv2.integral(img)
        x0, y0 = stats[:, cv2.CC_STAT_LEFT], stats[:, cv2.CC_STAT_TOP]
        w, h = stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT]
        mx = np.maximum(2, np.ceil(frac * w)).astype(np.int64)
        my = np.maximum(2, np.ceil(frac * h)).astype(np.int64)
        xa, xb = (x0 - mx).clip(0, self.ww), (x0 + w + mx).clip(0, self.ww)
        ya, yb = (y0 - my).clip(0, self.wh), (y0 + h + my).clip(0, self.wh)
        box = (ii[yb, xb] - ii[ya, xb] - ii[yb, xa] + ii[ya, xa]).astype(np.float64)
        return box, ((xb - xa) * (yb - ya)).astype(np.float64) - area

    def _surround_lab(
        self, sm: np.ndarray, stats: np.ndarray, mean_rgb: np.ndarray, area: np.ndarray
    ) -> np.ndarray | None:
        """(n, 3) Lab of each segment's surround (`_surround_sums`), or None when ``surround`` is 0: the
        table beside an object, not the whole image. A segment that fills its grown box (no surround)
        takes its own colour (no contrast)."""
        if self.config.surround <= 0:
            return None
        box, ring = self._surround_sums(sm, stats, area)
        has = ring > 0.5
        rgb = mean_rgb.copy()
        rgb[has] = (box[has] - mean_rgb[has] * area[has, None]) / ring[has, None]
        return self._to_lab(rgb)

    def _height_contrast(
        self, standing: np.ndarray, stats: np.ndarray, stand: np.ndarray, area: np.ndarray
    ) -> np.ndarray:
        """(n,) how much more of each segment stands than of its surround (`_surround_sums`; the whole
        image without one), at least 0: an object on the table stands in a surround that does not (1), a
        face of a block beside its other faces, or a piece of the arm along the arm, much less."""
        if self.config.surround <= 0:
            around = np.full(len(stand), float(standing.mean()))
        else:
            box, ring = self._surround_sums(standing.view(np.uint8), stats, area)
            has = ring > 0.5
            around = stand.copy()  # no surround: no contrast
            around[has] = (box[has] - stand[has] * area[has]) / ring[has]
        return (stand - around).clip(0.0, 1.0)

    def _static_saliency(
        self, mean_lab: np.ndarray, area: np.ndarray, total: float, surround_lab: np.ndarray | None = None
    ) -> np.ndarray:
        """Colour contrast, intensity contrast and colour bias of every segment, weighted.

        Contrast is to the image's mean colour and, with a surround (``surround`` > 0), the larger of
        that and the contrast to the segment's own surround: a slate box on a tan table differs little
        from a mean that the table, the floor and the robot set, and much from the table around it."""
        c = self.config
        g = mean_lab.T @ area / total
        colour = np.hypot(mean_lab[:, 1] - g[1], mean_lab[:, 2] - g[2])
        intensity = np.abs(mean_lab[:, 0] - g[0])
        if surround_lab is not None:
            d = mean_lab - surround_lab
            colour = np.maximum(colour, np.hypot(d[:, 1], d[:, 2]))
            intensity = np.maximum(intensity, np.abs(d[:, 0]))
        colour_contrast = (colour / 60.0).clip(0, 1)
        intensity_contrast = (intensity / 100.0).clip(0, 1)
        if self._ref_lab is not None:
            d = norm_rows(mean_lab[:, None, :] - self._ref_lab[None], 2).min(axis=1)
            bias = np.exp(-((d / 30.0) ** 2))
        else:
            bias = (np.hypot(mean_lab[:, 1] - 128.0, mean_lab[:, 2] - 128.0) / 60.0).clip(0, 1)
        return c.w_colour * colour_contrast + c.w_intensity * intensity_contrast + c.w_bias * bias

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
                d = norm_rows(self._bg_lab - mean_lab[j], 1)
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
        d = norm_rows(mean_lab[:, None, :] - self._bg_lab[None], 2).min(axis=1)
        return d < c.background_colour_dist

    def _segment_motion(self, edges: np.ndarray, lab: np.ndarray, cent: np.ndarray) -> np.ndarray:
        """Rigid shift of every kept segment over two frames, each matched to its nearest previous
        segment of similar colour (pixels at 160 wide); 0 for segments with no match."""
        c = self.config
        m = len(edges)
        disp = np.zeros(m)
        past = edges.copy()
        if self._prev_seg is not None and m and len(self._prev_seg[0]):
            p_edges, p_past, p_lab, p_cent = self._prev_seg
            dist = norm_rows(cent[:, None, :] - p_cent[None], 2) / self.diag
            cdist = norm_rows(lab[:, None, :] - p_lab[None], 2)
            cost = dist / c.match_max_dist + cdist / c.match_max_colour
            cost = np.where((dist < c.match_max_dist) & (cdist < c.match_max_colour), cost, np.inf)
            j = np.argmin(cost, axis=1)
            ok = np.isfinite(cost.min(axis=1))  # the cost at j
            past = np.where(ok[:, None], p_edges[j], edges)
            two_ago = np.where(ok[:, None], p_past[j], edges)
            disp = np.where(ok, rigid_shift(edges, two_ago, self.ww, self.wh, c.border_one_edge), 0.0)
            disp = disp / self.px_scale
        self._prev_seg = (edges, past, lab, cent)
        return ((disp - c.segment_move_low) / (c.segment_move_high - c.segment_move_low)).clip(0.0, 1.0)

    # -- full resolution -----------------------------------------------------------------------
    def refine(self, image: np.ndarray, full: np.ndarray, ids: np.ndarray, stats: np.ndarray, n: int) -> np.ndarray:
        """Full-resolution labels of the attended segments ``ids`` (0 elsewhere), from the
        nearest-neighbour upsampled working labels ``full``.

        The upsampled labels bleed one working pixel into the background around each segment; only
        the full-resolution pixels of their segment's own colour bin (on the blurred image) that are
        not of a remembered background colour, blurred or, with ``refine_own_colour``, unblurred, are
        kept (a table pixel of the red box's hue bin is table; so is one the blur gave the box's
        tint). A pixel's fate depends on itself, its label and its blur neighbourhood only, so the work is done on
        the box around the attended segments (working boxes from ``stats``, grown by a pixel of
        rounding and by the blur radius read around it) and gives the numbers of the whole image.
        Each test reads a pixel on its own, so only the attended pixels of the box are tested,
        gathered in raster order (``_gather``)."""
        out = np.zeros((self.h, self.w), dtype=np.int32)
        if not len(ids):
            return out
        c = self.config
        x0, y0, x1, y1 = self._refine_box(stats[ids])
        lut = np.zeros(n, dtype=np.int32)
        lut[ids] = ids
        crop = lut.take(full[y0:y1, x0:x1])  # attended labels only
        sm = self._smoothed_crop(image, x0, y0, x1, y1)
        # a segment's pixels share one colour bin: its bin upsampled is the label's bin
        seg_bin = cv2.resize(self._lab_id, (self.w, self.h), interpolation=cv2.INTER_NEAREST)[y0:y1, x0:x1]
        tables, lab_sm, lab_own, lift = _NO_TABLES, _NO_COLOURS, _NO_COLOURS, _NO_PIXELS
        own_colour = c.refine_own_colour and c.blur > 1
        if len(self._bg_lab):
            tables = self._background_tables()
            lab_sm = cv2.cvtColor(sm, cv2.COLOR_RGB2LAB)
            if own_colour:
                lab_own = cv2.cvtColor(np.ascontiguousarray(image[y0:y1, x0:x1]), cv2.COLOR_RGB2LAB)
            standing = self._standing_full(x0, y0, x1, y1)
            lift = _NO_PIXELS if standing is None else standing
        out[y0:y1, x0:x1] = _refine_pixels(
            crop,
            n,
            seg_bin,
            cv2.cvtColor(sm, cv2.COLOR_RGB2HSV),
            self._hue_lut,
            self._offset_lut if c.offset_hue_bins else self._hue_lut,
            self._val_lut,
            c.min_saturation,
            c.min_value,
            tables,
            self._near_lim2,
            lab_sm,
            lab_own,
            lift,
            c.refine_min_kept,
        )
        return out

    def _refine_box(self, box: np.ndarray) -> tuple[int, int, int, int]:
        """Full-resolution box (x0, y0, x1, y1) around working boxes, grown by a pixel of rounding."""
        sx, sy = self.to_full
        bx0, by0 = box[:, :2].min(axis=0).tolist()
        bx1, by1 = (box[:, :2] + box[:, 2:4]).max(axis=0).tolist()
        x0, y0 = max(math.floor(bx0 * sx) - 1, 0), max(math.floor(by0 * sy) - 1, 0)
        x1, y1 = min(math.ceil(bx1 * sx) + 1, self.w), min(math.ceil(by1 * sy) + 1, self.h)
        return x0, y0, x1, y1

    def _smoothed_crop(self, image: np.ndarray, x0: int, y0: int, x1: int, y1: int) -> np.ndarray:
        """The blurred full-resolution image on a box, read from a margin of the blur radius."""
        c = self.config
        if c.blur <= 1:
            return image[y0:y1, x0:x1]
        r = c.blur // 2  # the box filter reads at most this far on each side
        px0, py0 = max(x0 - r, 0), max(y0 - r, 0)
        sm = cv2.blur(image[py0 : min(y1 + r, self.h), px0 : min(x1 + r, self.w)], (c.blur, c.blur))
        return sm[y0 - py0 : y1 - py0, x0 - px0 : x1 - px0]


#: frame-difference motion above which a working pixel is not static (float32, as the motion image)
_STILL = np.float32(0.1)
#: no standing image (an empty one, for the kernels)
_NO_PIXELS = np.zeros((0, 0), dtype=bool)


@kernel
def _label_sums(
    labels: np.ndarray,
    n: int,
    sm: np.ndarray,
    motion: np.ndarray,
    still: np.float32,
    static: np.ndarray,
    static_frames: int,
    standing: np.ndarray,
) -> np.ndarray:
    """(n, 6) float64 per label: the sums of the smoothed image's R, G and B, the count of pixels static
    for ``static_frames`` frames or more, of standing pixels (0 with an empty ``standing``) and the sum
    of the motion; ``static`` (frames each pixel has been static: motion <= ``still``) is updated in
    place first. One raster-order pass: the numbers of ``np.bincount(labels, weights=...)`` of each."""
    out = np.zeros((n, 6))
    has_standing = standing.size > 0
    h, w = labels.shape
    for y in range(h):
        for x in range(w):
            k = labels[y, x]
            if motion[y, x] > still:
                static[y, x] = 0
            else:
                static[y, x] += 1
            out[k, 0] += sm[y, x, 0]
            out[k, 1] += sm[y, x, 1]
            out[k, 2] += sm[y, x, 2]
            if static[y, x] >= static_frames:
                out[k, 3] += 1.0
            if has_standing and standing[y, x]:
                out[k, 4] += 1.0
            out[k, 5] += motion[y, x]
    return out


@kernel
def _colour_bins(hsv: np.ndarray, hue_lut: np.ndarray, val_lut: np.ndarray, min_s: int, min_v: int) -> np.ndarray:
    """``Segmentation._colour_bins`` of an (h, w, 3) uint8 HSV image: ``hue_lut`` of the hue where saturation
    >= ``min_s`` and value >= ``min_v`` (chromatic), else ``val_lut`` of the value."""
    h, w = hsv.shape[0], hsv.shape[1]
    out = np.empty((h, w), dtype=np.uint8)
    for y in range(h):
        for x in range(w):
            if hsv[y, x, 1] >= min_s and hsv[y, x, 2] >= min_v:
                out[y, x] = hue_lut[hsv[y, x, 0]]
            else:
                out[y, x] = val_lut[hsv[y, x, 2]]
    return out


@kernel
def _near_colours(lab: np.ndarray, tables: np.ndarray, lim2: np.float32) -> np.ndarray:
    """(n,) bool: the uint8 Lab colours (n, 3) whose float32 squared distance to one of the colours
    of ``tables`` (k, 3, 256: each channel's squared distance per level), summed in channel order, is
    under ``lim2``."""
    n = lab.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        for t in range(tables.shape[0]):
            d2 = tables[t, 0, lab[i, 0]] + tables[t, 1, lab[i, 1]]
            d2 = d2 + tables[t, 2, lab[i, 2]]
            if d2 < lim2:
                out[i] = True
                break
    return out


@kernel
def _edges(img: np.ndarray, lim: int, period: int) -> np.ndarray:
    """``Segmentation._edges``: a pixel is an edge when its value differs by more than ``lim`` from its left
    or its upper neighbour's (with a ``period``, by the shorter way round)."""
    h, w = img.shape
    edge = np.zeros((h, w), dtype=np.bool_)
    for y in range(h):
        for x in range(w):
            v = np.int64(img[y, x])
            if x > 0 and _step(v, np.int64(img[y, x - 1]), period) > lim:
                edge[y, x] = True
            elif y > 0 and _step(v, np.int64(img[y - 1, x]), period) > lim:
                edge[y, x] = True
    return edge


@kernel
def _step(a: np.int64, b: np.int64, period: int) -> np.int64:
    """|a - b|, or with a ``period`` the shorter way round."""
    d = a - b if a >= b else b - a
    if period > 0 and period - d < d:
        return period - d
    return d


_NO_TABLES = np.zeros((0, 3, 256), dtype=np.float32)
_NO_COLOURS = np.zeros((0, 0, 3), dtype=np.uint8)


@kernel
def _refine_pixels(
    labels: np.ndarray,
    n: int,
    seg_bin: np.ndarray,
    hsv: np.ndarray,
    hue_lut: np.ndarray,
    offset_lut: np.ndarray,
    val_lut: np.ndarray,
    min_s: int,
    min_v: int,
    tables: np.ndarray,
    lim2: np.float32,
    lab_sm: np.ndarray,
    lab_own: np.ndarray,
    lift: np.ndarray,
    min_kept: float,
) -> np.ndarray:
    """``Segmentation.refine`` on a box: each labelled pixel (``labels`` > 0) is kept when its colour bin
    (``hsv``, the blurred box; or its offset bin) is its segment's (``seg_bin``) and, with remembered
    background colours (non-empty ``tables``), neither its blurred colour (``lab_sm``) nor, with a
    non-empty ``lab_own``, its own colour is a background colour, unless it stands (``lift``). A label
    that keeps less than ``min_kept`` of its pixels keeps them all, or those whose own colour is not a
    background colour when they are enough. Returns the kept pixels' labels (0 elsewhere)."""
    h, w = labels.shape
    use_bg = tables.shape[0] > 0
    use_own = use_bg and lab_own.size > 0
    has_lift = lift.size > 0
    keep = np.zeros((h, w), dtype=np.bool_)
    own_bg = np.zeros((h, w), dtype=np.bool_)
    kept = np.zeros(n, dtype=np.int64)
    whole = np.zeros(n, dtype=np.int64)
    for y in range(h):
        for x in range(w):
            k = labels[y, x]
            if k <= 0:
                continue
            chroma = hsv[y, x, 1] >= min_s and hsv[y, x, 2] >= min_v
            b = seg_bin[y, x]
            ok = (hue_lut[hsv[y, x, 0]] if chroma else val_lut[hsv[y, x, 2]]) == b
            ok = ok or (chroma and offset_lut[hsv[y, x, 0]] == b)
            if use_bg:
                up = has_lift and lift[y, x]
                if ok and not up and _near_one(lab_sm[y, x], tables, lim2):
                    ok = False
                if use_own and not up and _near_one(lab_own[y, x], tables, lim2):
                    own_bg[y, x] = True
                    ok = False
            keep[y, x] = ok
            whole[k] += 1
            if ok:
                kept[k] += 1
    lost = np.zeros(n, dtype=np.bool_)
    any_lost = False
    for k in range(1, n):
        if whole[k] > 0 and kept[k] < min_kept * whole[k]:
            lost[k] = True
            any_lost = True
    if any_lost and use_own:  # a lost label keeps its pixels of no background colour when they are enough
        clean = np.zeros(n, dtype=np.int64)
        for y in range(h):
            for x in range(w):
                k = labels[y, x]
                if k > 0 and lost[k] and not own_bg[y, x]:
                    clean[k] += 1
    out = np.zeros((h, w), dtype=np.int32)
    for y in range(h):
        for x in range(w):
            k = labels[y, x]
            if k <= 0:
                continue
            ok = keep[y, x]
            if not ok and lost[k]:
                ok = not (use_own and clean[k] >= min_kept * whole[k] and own_bg[y, x])
            if ok:
                out[y, x] = k
    return out


@kernel
def _near_one(lab: np.ndarray, tables: np.ndarray, lim2: np.float32) -> bool:
    """One uint8 Lab colour (3,) within the distance of ``_near_colours`` of a background colour."""
    for t in range(tables.shape[0]):
        d2 = tables[t, 0, lab[0]] + tables[t, 1, lab[1]]
        d2 = d2 + tables[t, 2, lab[2]]
        if d2 < lim2:
            return True
    return False


@kernel
def _region_edges(bins: np.ndarray, standing: np.ndarray) -> np.ndarray:
    """The boundaries of the regions of equal colour bin (``_edges`` of ``bins``), and of what stands
    with a non-empty ``standing`` (``_edges`` of it): a pixel unlike its left or upper neighbour."""
    h, w = bins.shape
    has_standing = standing.size > 0
    edge = np.zeros((h, w), dtype=np.bool_)
    for y in range(h):
        for x in range(w):
            b = bins[y, x]
            if x > 0 and (bins[y, x - 1] != b or has_standing and standing[y, x - 1] != standing[y, x]):
                edge[y, x] = True
            elif y > 0 and (bins[y - 1, x] != b or has_standing and standing[y - 1, x] != standing[y, x]):
                edge[y, x] = True
    return edge


@kernel
def _chroma_steps(hsv: np.ndarray, chromatic: np.ndarray, edge: np.ndarray, sat_lim: int, hue_lim: int) -> np.ndarray:
    """``Segmentation._chroma_cut``'s steps: the pixels off ``edge`` whose saturation differs from their left
    or upper neighbour's by more than ``sat_lim`` (when > 0), or, chromatic, whose hue (an angle, 0-179) by
    more than ``hue_lim`` (when > 0)."""
    h, w = edge.shape
    step = np.zeros((h, w), dtype=np.bool_)
    for y in range(h):
        for x in range(w):
            if edge[y, x]:
                continue
            s, hue = np.int64(hsv[y, x, 1]), np.int64(hsv[y, x, 0])
            for k in range(2):
                if k == 0 and x == 0 or k == 1 and y == 0:
                    continue
                yy, xx = (y, x - 1) if k == 0 else (y - 1, x)
                if sat_lim > 0 and _step(s, np.int64(hsv[yy, xx, 1]), 0) > sat_lim:
                    step[y, x] = True
                if hue_lim > 0 and chromatic[y, x] and _step(hue, np.int64(hsv[yy, xx, 0]), 180) > hue_lim:
                    step[y, x] = True
    return step


@kernel
def _with_inner_pixel(labels: np.ndarray, n: int) -> np.ndarray:
    """(n,) bool: the labels of a label image that have an inner pixel, one whose four neighbours carry its label."""
    h, w = labels.shape
    out = np.zeros(n, dtype=np.bool_)
    for y in range(1, h - 1):
        for x in range(1, w - 1):
            k = labels[y, x]
            if labels[y - 1, x] == k and labels[y + 1, x] == k and labels[y, x - 1] == k and labels[y, x + 1] == k:
                out[k] = True
    return out


def rigid_shift(now: np.ndarray, past: np.ndarray, width: float, height: float, one_edge: bool = True) -> np.ndarray:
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


def norm_rows(x: np.ndarray, axis: int) -> np.ndarray:
    """``np.linalg.norm(x, axis=axis)`` of a real float array without its argument handling: the
    same square root of the same sum of squares (numpy's own code for this case)."""
    return np.sqrt(np.add.reduce(x * x, axis=axis))


def support_plane(
    inv: np.ndarray, tolerance: float, previous: np.ndarray | None = None, candidates: int = 64
) -> np.ndarray:
    """(a, b, c) of the plane most pixels of an inverse-depth image (h, w) lie on: 1/z = a u + b v + c, u
    and v the pixel's column and row; (0, 0, 0) (no plane) when fewer than three pixels are known.

    A consensus fit: the candidates are the planes through ``candidates`` triples of known pixels (a
    fixed pattern, the same on every call, so the fit is deterministic) and ``previous``; a pixel is on a
    plane when its inverse depth is within ``tolerance`` of the plane's (a share of it). The candidate
    with the most pixels on it is refitted by least squares on those pixels, twice. A least-squares start
    on every pixel was pulled off the table by the arm when it covered a sixth of the image (proc-train-47);
    the consensus is not, as long as the table is the largest plane in view."""
    h, w = inv.shape
    v, u = np.mgrid[0:h, 0:w]
    design = np.stack([u.ravel(), v.ravel(), np.ones(h * w)], axis=1).astype(np.float64)
    target = inv.ravel().astype(np.float64)
    known = np.flatnonzero(np.isfinite(target) & (target > 0))
    if known.size < 3:
        return np.zeros(3)
    picks = known[(_PLANE_PATTERN[:candidates] * known.size).astype(np.int64)]  # (k, 3) pixel indices
    triples = design[picks]
    solvable = np.abs(np.linalg.det(triples)) > 1e-6
    planes = np.linalg.solve(triples[solvable], target[picks][solvable][..., None])[..., 0]  # (k', 3)
    if previous is not None:
        planes = np.vstack([np.asarray(previous, dtype=np.float64)[None], planes])
    if not len(planes):
        return np.zeros(3)
    x, y = design[known], target[known]
    coef = planes[int(np.argmax(_plane_support(x, y, planes, tolerance)))]
    for _ in range(2):
        inliers = np.abs(y - x @ coef) < tolerance * np.abs(x @ coef)
        if np.count_nonzero(inliers) < 3:
            break
        coef = np.linalg.lstsq(x[inliers], y[inliers], rcond=None)[0]
    return coef


@kernel
def _plane_support(x: np.ndarray, y: np.ndarray, planes: np.ndarray, tolerance: float) -> np.ndarray:
    """(k,) the number of pixels (rows of ``x``: u, v, 1; ``y``: their inverse depth) within ``tolerance``
    of each plane's inverse depth (a share of it), without the (pixels, planes) matrix of fits."""
    k = planes.shape[0]
    count = np.zeros(k, dtype=np.int64)
    for j in range(k):
        a, b, c = planes[j, 0], planes[j, 1], planes[j, 2]
        for i in range(x.shape[0]):
            fit = x[i, 0] * a + x[i, 1] * b + x[i, 2] * c
            if abs(y[i] - fit) < tolerance * abs(fit):
                count[j] += 1
    return count


#: `support_plane`'s pixel triples: fractions of the known pixels' count (a fixed pattern, not a draw per call).
_PLANE_PATTERN = np.random.default_rng(0).random((256, 3))
