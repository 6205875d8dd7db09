"""Section III-B: colour regions, the segments before saliency.

The image is smoothed, each pixel is labelled by colour (hue bin when saturated, intensity bin
otherwise; pixels of a remembered background colour form a class of their own) and the connected regions
of equal label are the segments (pixels on a label boundary belong to none). Inside one colour bin, a
step of saturation or hue between neighbours that parts two regions of the bin is a boundary too
(``saturation_edge``, ``hue_edge``); a region that the hue bins shatter and that bins offset by half a
bin keep whole takes its offset bin (``offset_hue_bins``); with a depth image, the outline of what stands
on the support plane is a boundary. The per-pixel passes are compiled kernels (jit.py).
"""

from __future__ import annotations

import cv2
import numpy as np

from .attention_config import AttentionConfig
from .jit import kernel

__all__ = ["ColourRegions", "NO_PIXELS"]

#: no image (an empty one, for the kernels' optional arguments)
NO_PIXELS = np.zeros((0, 0), dtype=bool)


class ColourRegions:
    """The colour bins and regions of ``Segmentation`` (a mixin: the background colours are its memory)."""

    config: AttentionConfig
    w: int
    wh: int
    ww: int
    work_image: np.ndarray
    _lab_id: np.ndarray
    _bg_lab: np.ndarray
    _tables_of: np.ndarray | None
    _tables: np.ndarray
    _levels: np.ndarray
    _hue_lut: np.ndarray
    _offset_lut: np.ndarray
    _val_lut: np.ndarray
    _near_lim2: np.float32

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
        edge = _region_edges(lab_id, NO_PIXELS if standing is None else standing)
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
        # the chromatic pixels' offset bins (the background class and the lightness bins stay), the
        # shattered pixels, and the regions of one offset bin among the chromatic pixels
        offset, shattered, inside, count = _offset_bins(hsv, lab_id, chromatic, labels, small, self._offset_lut)
        if count < min_area:
            return None
        m, regions, region_stats, _ = cv2.connectedComponentsWithStats(inside.view(np.uint8), connectivity=4)
        area = region_stats[:, cv2.CC_STAT_AREA]
        take = (area >= min_area) & _mostly(regions, m, shattered, area) & _with_inner_pixel(regions, m)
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
        return _core_cut(segs, cores, n, step, c.min_area_frac * self.wh * self.ww)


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
def _core_cut(segs: np.ndarray, cores: np.ndarray, n_cores: int, step: np.ndarray, min_area: float) -> np.ndarray:
    """``_chroma_cut``'s cut: the step pixels with two different cores of their own segment within two
    pixels (a 5 x 5 window clipped to the image), each core at least ``min_area`` pixels (core 0, the
    edges and steps, is none)."""
    h, w = step.shape
    area = np.zeros(n_cores, dtype=np.int64)
    for y in range(h):
        for x in range(w):
            area[cores[y, x]] += 1
    cut = np.zeros((h, w), dtype=np.bool_)
    for y in range(h):
        for x in range(w):
            if not step[y, x]:
                continue
            s = segs[y, x]
            first = -1
            for yy in range(max(y - 2, 0), min(y + 3, h)):
                for xx in range(max(x - 2, 0), min(x + 3, w)):
                    k = cores[yy, xx]
                    if k == 0 or segs[yy, xx] != s or area[k] < min_area:
                        continue
                    if first < 0:
                        first = k
                    elif k != first:
                        cut[y, x] = True
            # (the window's two cores part the segment: the step between them is a boundary)
    return cut


@kernel
def _offset_bins(
    hsv: np.ndarray, bins: np.ndarray, chromatic: np.ndarray, labels: np.ndarray, small: np.ndarray, lut: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """``_offset_regions``' pixels: the offset bin of each chromatic pixel (``lut`` of its hue; others keep
    ``bins``), the chromatic pixels of a ``small`` label (shattered), the chromatic pixels off the offset
    bins' boundaries (``_region_edges`` of the offset bins), and the count of shattered pixels."""
    h, w = bins.shape
    offset = np.empty((h, w), dtype=np.uint8)
    shattered = np.zeros((h, w), dtype=np.bool_)
    count = 0
    for y in range(h):
        for x in range(w):
            if chromatic[y, x]:
                offset[y, x] = lut[hsv[y, x, 0]]
                if small[labels[y, x]]:
                    shattered[y, x] = True
                    count += 1
            else:
                offset[y, x] = bins[y, x]
    inside = np.zeros((h, w), dtype=np.bool_)
    for y in range(h):
        for x in range(w):
            v = offset[y, x]
            on_edge = x > 0 and offset[y, x - 1] != v or y > 0 and offset[y - 1, x] != v
            inside[y, x] = chromatic[y, x] and not on_edge
    return offset, shattered, inside, count


@kernel
def _mostly(labels: np.ndarray, n: int, mask: np.ndarray, area: np.ndarray) -> np.ndarray:
    """(n,) bool: the labels of which more than half of the pixels (``area`` each) are in ``mask``."""
    h, w = labels.shape
    count = np.zeros(n, dtype=np.int64)
    for y in range(h):
        for x in range(w):
            if mask[y, x]:
                count[labels[y, x]] += 1
    out = np.zeros(n, dtype=np.bool_)
    for k in range(n):
        out[k] = 2 * count[k] > area[k]
    return out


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
