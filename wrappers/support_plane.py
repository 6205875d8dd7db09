"""Beyond the paper: the support plane (the table) in the depth image, and what stands on it.

Seen by a pinhole camera, a plane's inverse depth is affine in the pixel coordinates, so the support
plane is fitted to the working image's inverse depth (area-averaged) as 1/z = a u + b v + c
(``support_plane``: a consensus over planes through fixed pixel triples, then least squares on the
plane's pixels), once every ``elevation_refit`` frames (the camera is fixed on the head). A pixel
*stands* when its 1/z exceeds the plane's by more than ``elevation`` of it; a pixel of unknown depth
(NaN) or beyond the plane's horizon does not. ``segmentation.py`` cuts what stands from the background.
"""

from __future__ import annotations

import cv2
import numpy as np

from .attention_config import AttentionConfig
from .jit import kernel

__all__ = ["SupportPlane", "support_plane"]


class SupportPlane:
    """The support plane of a fixed camera's depth images and the standing pixels of each frame."""

    def __init__(self, work_shape: tuple[int, int], image_shape: tuple[int, int], config: AttentionConfig) -> None:
        self.config = config
        self.wh, self.ww = work_shape
        self.h, self.w = image_shape
        self.reset()

    def reset(self) -> None:
        """Forget the plane and the last depth image."""
        self._plane: np.ndarray | None = None  # the support plane's inverse depth, (wh, ww) float32
        self.coef = np.zeros(3)  # 1/z = a u + b v + c in working pixels (centres)
        self._age = 0
        self._depth: np.ndarray | None = None  # this frame's depth (m), full resolution
        #: this frame's standing working pixels (bool, ``elevation``), or None without a depth image
        self.standing: np.ndarray | None = None

    def update(self, depth: np.ndarray | None) -> np.ndarray | None:
        """(wh, ww) bool: the working pixels nearer than the support plane by ``elevation`` of its depth,
        or None without a depth image (or with ``elevation`` 0); refits the plane when it is due (the last
        plane is a candidate)."""
        c = self.config
        self._depth = depth
        if depth is None or c.elevation <= 0:
            self.standing = None
            return None
        inv = np.float32(1.0) / depth
        if inv.shape != (self.wh, self.ww):
            inv = cv2.resize(inv, (self.ww, self.wh), interpolation=cv2.INTER_AREA)
        if self._plane is None or self._age >= c.elevation_refit:
            previous = self.coef if self._plane is not None else None
            self.coef = support_plane(inv, 0.5 * c.elevation, previous)
            a, b, k = self.coef
            u = np.arange(self.ww, dtype=np.float64)
            v = np.arange(self.wh, dtype=np.float64)[:, None]
            self._plane = (a * u + b * v + k).astype(np.float32)
            self._age = 0
        self._age += 1
        plane = self._plane
        self.standing = (inv > plane * np.float32(1.0 + c.elevation)) & (plane > 0)
        return self.standing

    def standing_full(self, x0: int, y0: int, x1: int, y1: int) -> np.ndarray | None:
        """The standing pixels at full resolution on a box (bool), from this frame's depth and plane."""
        if self._depth is None or self.standing is None:
            return None
        a, b, k = self.coef
        sx, sy = self.ww / self.w, self.wh / self.h  # a full pixel's centre in working pixels
        u = (np.arange(x0, x1, dtype=np.float64) + 0.5) * sx - 0.5
        v = ((np.arange(y0, y1, dtype=np.float64) + 0.5) * sy - 0.5)[:, None]
        plane = (a * u + b * v + k).astype(np.float32)
        inv = np.float32(1.0) / self._depth[y0:y1, x0:x1]
        return (inv > plane * np.float32(1.0 + self.config.elevation)) & (plane > 0)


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
