"""Section III-B: protoobject masks at full resolution, the attended segments refined pixel by pixel.

The working labels upsampled bleed one working pixel into the background around each segment; only the
full-resolution pixels of their segment's own colour bin (on the blurred image) that are not of a
remembered background colour, blurred or, with ``refine_own_colour``, unblurred, are kept (a table pixel
of the red box's hue bin is table; so is one the blur gave the box's tint), unless they stand on the
support plane; a mask that would keep less than ``refine_min_kept`` of its upsampled pixels keeps them
all (refining trims, it never erases).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .jit import kernel
from .regions import NO_PIXELS, ColourRegions
from .support_plane import SupportPlane

__all__ = ["MaskRefiner"]


class MaskRefiner(ColourRegions):
    """The full-resolution masks of ``Segmentation`` (a mixin over its colour bins and background memory)."""

    h: int
    to_full: tuple[float, float]
    support: SupportPlane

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
        tables, lift, own = _NO_TABLES, NO_PIXELS, _NO_COLOURS
        if len(self._bg_lab):
            tables = self._background_tables()
            if c.refine_own_colour and c.blur > 1:
                own = np.ascontiguousarray(image[y0:y1, x0:x1])
            standing = self.support.standing_full(x0, y0, x1, y1)
            lift = NO_PIXELS if standing is None else standing
        # each test reads a pixel on its own: the attended pixels are gathered in raster order and only
        # they are converted (HSV; Lab with background colours) and tested
        where, labels, bins, sm_px, own_px, lift_px = _gather(
            crop, np.ascontiguousarray(seg_bin), np.ascontiguousarray(sm), own, lift
        )
        if not len(where):
            return out
        lab_sm = cv2.cvtColor(sm_px, cv2.COLOR_RGB2LAB) if len(tables) else _NO_COLOURS
        lab_own = cv2.cvtColor(own_px, cv2.COLOR_RGB2LAB) if own_px.size else _NO_COLOURS
        kept = _refine_pixels(
            labels,
            n,
            bins,
            cv2.cvtColor(sm_px, cv2.COLOR_RGB2HSV),
            self._hue_lut,
            self._offset_lut if c.offset_hue_bins else self._hue_lut,
            self._val_lut,
            c.min_saturation,
            c.min_value,
            tables,
            self._near_lim2,
            lab_sm,
            lab_own,
            lift_px,
            c.refine_min_kept,
        )
        box = np.zeros(crop.shape, dtype=np.int32)
        box.ravel()[where] = kept[0]  # (box is contiguous: its ravel is a view)
        out[y0:y1, x0:x1] = box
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
def _gather(
    labels: np.ndarray, bins: np.ndarray, sm: np.ndarray, own: np.ndarray, lift: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The pixels of a box with a label > 0, in raster order: their flat indices, and as (1, n) images their
    labels, bins, smoothed colours, own colours (with a non-empty ``own``) and standing (with a non-empty
    ``lift``)."""
    h, w = labels.shape
    n = 0
    for y in range(h):
        for x in range(w):
            if labels[y, x] > 0:
                n += 1
    where = np.empty(n, dtype=np.int64)
    lab1 = np.empty((1, n), dtype=labels.dtype)
    bin1 = np.empty((1, n), dtype=bins.dtype)
    sm1 = np.empty((1, n, 3), dtype=np.uint8)
    own1 = np.empty((1, n if own.size else 0, 3), dtype=np.uint8)
    lift1 = np.zeros((1, n if lift.size else 0), dtype=np.bool_)
    i = 0
    for y in range(h):
        for x in range(w):
            if labels[y, x] > 0:
                where[i] = y * w + x
                lab1[0, i] = labels[y, x]
                bin1[0, i] = bins[y, x]
                for ch in range(3):
                    sm1[0, i, ch] = sm[y, x, ch]
                if own.size:
                    for ch in range(3):
                        own1[0, i, ch] = own[y, x, ch]
                if lift.size:
                    lift1[0, i] = lift[y, x]
                i += 1
    return where, lab1, bin1, sm1, own1, lift1


@kernel
def _near_one(lab: np.ndarray, tables: np.ndarray, lim2: np.float32) -> bool:
    """One uint8 Lab colour (3,) within the distance of ``_near_colours`` of a background colour."""
    for t in range(tables.shape[0]):
        d2 = tables[t, 0, lab[0]] + tables[t, 1, lab[1]]
        d2 = d2 + tables[t, 2, lab[2]]
        if d2 < lim2:
            return True
    return False
