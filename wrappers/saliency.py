"""Section III-B: the saliency cues of a segment: colour and intensity contrast, colour bias, height and motion.

Contrast is to the image's mean colour and, with a surround (``surround`` > 0), the larger of that and
the contrast to the segment's own surround (its box grown by ``surround``, from one integral image);
colour bias is the similarity to ``reference_colours`` (chroma without them); height contrast is how much
more of a segment stands on the support plane than of its surround; motion is each kept segment's rigid
shift over two frames (``rigid_shift``), matched to its nearest previous segment of similar colour.
``Segmentation`` (segmentation.py) weighs them into each segment's score.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from .attention_config import AttentionConfig
from .jit import kernel

__all__ = ["SaliencyCues", "rigid_shift", "norm_rows"]


class SaliencyCues:
    """The saliency cues of ``Segmentation`` (a mixin: the segmentation's geometry and memory are its own)."""

    config: AttentionConfig
    wh: int
    ww: int
    diag: float
    px_scale: float
    _ref_lab: np.ndarray | None
    _prev_seg: tuple[np.ndarray, ...] | None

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
        planes = img if img.ndim == 3 else img[:, :, None]
        box, size = _box_sums(np.ascontiguousarray(planes), stats, float(self.config.surround))
        return (box if img.ndim == 3 else box[:, 0]), size - area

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


def rigid_shift(now: np.ndarray, past: np.ndarray, width: float, height: float, one_edge: bool = True) -> np.ndarray:
    """Rigid translation (pixels) of boxes given as edges (x0, y0, x1, y1), (n, 4) each.

    An edge counts only if it is off the image border in both frames; the translation along an
    axis is the smaller shift of its two edges when both move the same way (0 when they disagree,
    as when the arm covers or uncovers one side of a still object), or, with ``one_edge``, the one
    valid edge's shift (a region cut by the image border cannot be told from background that the
    arm covers or uncovers, so ``one_edge=False`` leaves such an axis at 0)."""
    return _rigid_shift(
        np.ascontiguousarray(now, dtype=np.float64),
        np.ascontiguousarray(past, dtype=np.float64),
        float(width),
        float(height),
        bool(one_edge),
    )


@kernel
def _rigid_shift(now: np.ndarray, past: np.ndarray, width: float, height: float, one_edge: bool) -> np.ndarray:
    """``rigid_shift`` row by row: per axis, the smaller shift of the two edges when both move the same way
    and both are off the border, else the one edge's (``one_edge``) or 0; ``math.hypot`` of the two axes."""
    n = now.shape[0]
    out = np.empty(n)
    limit = (width - 1.0, height - 1.0)
    for i in range(n):
        shift = [0.0, 0.0]
        for ax in range(2):
            ok_lo = min(now[i, ax], past[i, ax]) > 1.0
            ok_hi = max(now[i, ax + 2], past[i, ax + 2]) < limit[ax]
            d_lo, d_hi = now[i, ax] - past[i, ax], now[i, ax + 2] - past[i, ax + 2]
            if ok_lo and ok_hi:
                s_lo = 1.0 if d_lo > 0 else (-1.0 if d_lo < 0 else 0.0)
                s_hi = 1.0 if d_hi > 0 else (-1.0 if d_hi < 0 else 0.0)
                shift[ax] = s_lo * min(abs(d_lo), abs(d_hi)) if s_lo == s_hi else 0.0
            elif one_edge:
                shift[ax] = d_lo if ok_lo else (d_hi if ok_hi else 0.0)
        out[i] = math.hypot(shift[0], shift[1])
    return out


def norm_rows(x: np.ndarray, axis: int) -> np.ndarray:
    """``np.linalg.norm(x, axis=axis)`` of a real float array without its argument handling: the
    same square root of the same sum of squares (numpy's own code for this case)."""
    return np.sqrt(np.add.reduce(x * x, axis=axis))


@kernel
def _box_sums(img: np.ndarray, stats: np.ndarray, frac: float) -> tuple[np.ndarray, np.ndarray]:
    """``SaliencyCues._surround_sums``: each label's box (``stats`` rows: left, top, width, height) grown by
    ``frac`` of its width and height on each side, at least two pixels, clipped to the image; the sums of
    each channel of ``img`` (h, w, c) over it (float64 of exact integer sums, from one integral image) and
    its pixel count."""
    h, w, nc = img.shape
    ii = np.zeros((h + 1, w + 1, nc), dtype=np.int64)
    for y in range(h):
        for x in range(w):
            for ch in range(nc):
                ii[y + 1, x + 1, ch] = img[y, x, ch] + ii[y, x + 1, ch] + ii[y + 1, x, ch] - ii[y, x, ch]
    n = stats.shape[0]
    box = np.zeros((n, nc))
    size = np.zeros(n)
    for k in range(n):
        x0, y0, bw, bh = stats[k, 0], stats[k, 1], stats[k, 2], stats[k, 3]
        mx, my = max(2, math.ceil(frac * bw)), max(2, math.ceil(frac * bh))
        xa, xb = min(max(x0 - mx, 0), w), min(max(x0 + bw + mx, 0), w)
        ya, yb = min(max(y0 - my, 0), h), min(max(y0 + bh + my, 0), h)
        for ch in range(nc):
            box[k, ch] = ii[yb, xb, ch] - ii[ya, xb, ch] - ii[yb, xa, ch] + ii[ya, xa, ch]
        size[k] = (xb - xa) * (yb - ya)
    return box, size
