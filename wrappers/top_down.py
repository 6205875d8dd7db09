"""Section IV-C: the top-down prior P(E) and the combined self map w P(S) + (1 - w) P(E).

P(E) says where the arm can appear, from what the robot knows of its own body:

* a smoothed mixture of Gaussians along the straight line from an image corner (``line_start``,
  bottom-left by default) to the end effector's pixel (from the robot's kinematics and camera model),
  read as the Gaussian of each node centre's distance to that segment (the continuous,
  max-normalised form of Gaussians centred along it), scaled from ``floor`` to ``line_peak``;
* maximised with ``mask_peak`` on the masks of the attended protoobjects whose P(self) exceeds
  ``kappa``.

The line prior is computed on the visual field's nodes and upsampled to pixels; the combined map
w P(S) + (1 - w) P(E) is formed at pixel resolution and pooled back to the nodes. Without an end
effector pixel (missing or non-finite) the line term is 0 and P(E) is ``floor`` off the masks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import cv2
import numpy as np

from .jit import kernel
from .validation import FLAG, OPEN_PROBABILITY, POSITIVE, PROBABILITY, Custom, Rule, is_real, validate
from .visual_field import NodeGrid

__all__ = ["TopDownConfig", "TopDown", "LinePrior", "combine_top_down"]


def _image_point(value: object) -> bool:
    return isinstance(value, (tuple, list)) and len(value) == 2 and all(is_real(x) and 0 <= x <= 1 for x in value)


@dataclass(frozen=True)
class TopDownConfig:
    """Parameters of the top-down prior P(E) (section IV-C)."""

    weight: float = 0.2  # w in w P(S) + (1 - w) P(E); chosen on proc-val with the arm chain, docs/METHOD.md
    kappa: float = 0.8  # P(self) above which a protoobject's mask enters P(E); paper Table II
    line_start: tuple[float, float] = (0.0, 1.0)  # (u, v) as image fractions: bottom-left; paper IV-C
    sigma: float = 0.08  # Gaussian width along the line, fraction of the image width; chosen, idem
    line_peak: float = 0.9  # P(E) on the line; chosen, idem
    mask_peak: float = 1.0  # P(E) on a self protoobject's mask; chosen, idem
    floor: float = 0.3  # P(E) far from any embodiment cue; chosen, idem
    use_chain: bool = True  # with the arm's chain (arm_uv) the prior follows it, not the straight line; docs/METHOD.md
    chain_sigma: float = 0.06  # Gaussian width around the chain, fraction of the image width; chosen

    RULES: ClassVar[dict[str, Rule]] = {
        "weight": OPEN_PROBABILITY,
        "kappa": PROBABILITY,
        "line_start": Custom(_image_point, "(u, v), two numbers in [0, 1] (fractions of the image)"),
        "sigma": POSITIVE,
        "line_peak": PROBABILITY,
        "mask_peak": PROBABILITY,
        "floor": PROBABILITY,
        "use_chain": FLAG,
        "chain_sigma": POSITIVE,
    }

    ORDER: ClassVar[tuple[tuple[str, str, bool], ...]] = (
        ("floor", "line_peak", False),
    )  # (low, high, strict): low < high when strict, else low <= high

    def __post_init__(self) -> None:
        validate(self, self.RULES, self.ORDER)


class LinePrior:
    """exp(-d^2 / 2 sigma^2) with d the distance of fixed points (u, v) to the segment from a fixed
    start to a given end point, all in pixels."""

    def __init__(self, u: np.ndarray, v: np.ndarray, start_uv: tuple[float, float], sigma_px: float) -> None:
        self.start = (float(start_uv[0]), float(start_uv[1]))
        # the points relative to the line start, read every frame
        self._u0, self._v0 = u - self.start[0], v - self.start[1]
        self.sigma_px = float(sigma_px)

    def __call__(self, end_uv: np.ndarray | None) -> np.ndarray:
        """The prior on the points; zeros when ``end_uv`` is None or not finite."""
        if end_uv is None or not np.all(np.isfinite(end_uv)):
            return np.zeros(self._u0.shape)
        u0, v0 = self.start
        du, dv = float(end_uv[0]) - u0, float(end_uv[1]) - v0
        seg2 = du * du + dv * dv
        if seg2 > 0:
            t = ((self._u0 * du + self._v0 * dv) / seg2).clip(0.0, 1.0)
        else:
            t = np.zeros_like(self._u0)
        d2 = (self._u0 - t * du) ** 2 + (self._v0 - t * dv) ** 2
        return np.exp(-d2 / (2.0 * self.sigma_px**2))


def _segments(points: np.ndarray) -> np.ndarray:
    """(m, 4) float64 rows (u0, v0, u1, v1): the polyline's segments whose both ends are finite."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    seg = np.concatenate([pts[:-1], pts[1:]], axis=1)
    return seg if np.isfinite(pts).all() else seg[np.isfinite(seg).all(axis=1)]  # (all finite: the usual case)


def chain_distance(points: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Distance of the points (u, v) (arrays of one shape, pixels) to the polyline through ``points``
    (n, 2) pixels; segments with a non-finite end are skipped (inf where none is left)."""
    seg = _segments(points)
    uf = np.ascontiguousarray(u, dtype=np.float64).ravel()
    vf = np.ascontiguousarray(v, dtype=np.float64).ravel()
    return _chain_distance(seg, uf, vf).reshape(np.shape(u))


@kernel
def _chain_distance(seg: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Each point's distance to the nearest of the segments (m, 4) rows (u0, v0, u1, v1), inf with none:
    the projection onto each segment clipped to its ends, ``math.hypot`` of the rest."""
    out = np.full(u.size, np.inf)
    for j in range(seg.shape[0]):
        u0, v0 = seg[j, 0], seg[j, 1]
        du, dv = seg[j, 2] - u0, seg[j, 3] - v0
        seg2 = du * du + dv * dv
        if not seg2 > 0:
            seg2 = 1.0
        for i in range(u.size):
            uu, vv = u[i] - u0, v[i] - v0
            t = min(max((uu * du + vv * dv) / seg2, 0.0), 1.0)
            d = math.hypot(uu - t * du, vv - t * dv)
            if d < out[i]:
                out[i] = d
    return out


def chain_mask(points: np.ndarray, shape: tuple[int, int], radius: float) -> np.ndarray:
    """(h, w) bool: the pixels within about ``radius`` pixels of the polyline through ``points`` (n, 2)
    (u, v), drawn as thick segments with round ends; segments with a non-finite end are skipped."""
    mask = np.zeros(shape, dtype=np.uint8)
    thickness = 2 * int(round(radius)) + 1
    for u0, v0, u1, v1 in np.clip(_segments(points), -100_000.0, 100_000.0).tolist():  # OpenCV draws in int
        cv2.line(mask, (round(u0 - 0.5), round(v0 - 0.5)), (round(u1 - 0.5), round(v1 - 0.5)), 1, thickness)
    return mask.view(bool)


def combine_top_down(p_self: np.ndarray, p_e: np.ndarray, config: TopDownConfig) -> np.ndarray:
    """Section IV-C: w P(S) + (1 - w) P(E)."""
    return config.weight * p_self + (1.0 - config.weight) * p_e


class TopDown:
    """P(E) on the visual field's ``NodeGrid`` and its combination with P(S), per frame."""

    def __init__(self, grid: NodeGrid, config: TopDownConfig | None = None) -> None:
        self.config = td = config or TopDownConfig()
        self.grid = grid
        uu, vv = grid.centres()
        self.line = LinePrior(uu, vv, (td.line_start[0] * grid.w, td.line_start[1] * grid.h), td.sigma * grid.w)
        self._uu, self._vv = uu, vv

    def chain(self, arm_uv: np.ndarray) -> np.ndarray:
        """The arm-chain prior on the nodes: exp(-d^2 / 2 sigma^2), d the distance to the chain."""
        sigma = self.config.chain_sigma * self.grid.w
        d = chain_distance(arm_uv, self._uu, self._vv)
        return np.exp(-(d**2) / (2.0 * sigma**2))

    def prior(
        self,
        ee_uv: np.ndarray | None,
        labels: np.ndarray,
        self_labels: np.ndarray,
        n_labels: int,
        arm_uv: np.ndarray | None = None,
    ) -> np.ndarray:
        """P(E) (H, W) float32: the line prior to ``ee_uv``, raised to ``mask_peak`` on the pixels of
        ``labels`` (an (H, W) label image) whose label is in ``self_labels`` (labels < ``n_labels``)."""
        td = self.config
        along = self.chain(arm_uv) if (arm_uv is not None and td.use_chain) else self.line(ee_uv)
        p_e = td.floor + (td.line_peak - td.floor) * along
        p_e = self.grid.upsample(p_e, (self.grid.h, self.grid.w))
        if len(self_labels):
            lut = np.zeros(n_labels, dtype=np.float32)
            lut[self_labels] = td.mask_peak
            p_e = np.maximum(p_e, lut.take(labels))
        return p_e

    def combine(self, pixel_self: np.ndarray, p_e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(pixel map float32 (H, W), node map (Gh, Gw)) of w P(S) + (1 - w) P(E)."""
        pix = combine_top_down(pixel_self, p_e, self.config).astype(np.float32, copy=False)
        return pix, self.grid.pool(pix)
