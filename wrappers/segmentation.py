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

from dataclasses import dataclass

import cv2
import numpy as np

from .attention_config import AttentionConfig
from .jit import kernel
from .masks import MaskRefiner
from .regions import NO_PIXELS, _with_inner_pixel
from .saliency import SaliencyCues, norm_rows, rigid_shift
from .support_plane import SupportPlane, support_plane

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


class Segmentation(MaskRefiner, SaliencyCues):
    """Colour segments, saliency and the background memory on (H, W, 3) uint8 frames (the colour regions,
    the saliency cues, the full-resolution masks and the support plane are in regions.py, saliency.py,
    masks.py and support_plane.py)."""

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
        self.support = SupportPlane((self.wh, self.ww), (self.h, self.w), c)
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
        self.support.reset()
        #: the last frame area-averaged to the working resolution (uint8 RGB, before the blur)
        self.work_image = np.zeros((self.wh, self.ww, 3), dtype=np.uint8)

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

    def update(self, image: np.ndarray, depth: np.ndarray | None = None) -> Segments:
        """Segment one frame (and its ``depth``, metres, when given), score every segment and update
        the background memory."""
        c = self.config
        standing = self.support.update(depth)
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
            NO_PIXELS if standing is None else standing,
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

    @property
    def standing(self) -> np.ndarray | None:
        """This frame's standing working pixels (bool, ``elevation``), or None without a depth image."""
        return self.support.standing


#: frame-difference motion above which a working pixel is not static (float32, as the motion image)
_STILL = np.float32(0.1)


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
