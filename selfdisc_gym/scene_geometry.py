"""Geometry of the scene checks, numpy only: footprints and their gaps, the head camera's projection, rays.

Used by the spec validation (``scenes.validate_scene``: objects may not overlap) and by the procedural
suites (``procedural.py``: every object apart, visible from the head camera and reachable). No pybullet
client is needed:

- :func:`footprint` is an object's outline on the table (a box's or truck's rotated rectangle, a cylinder's
  or sphere's disc as a circumscribed 24-gon); :func:`footprint_gap` is the signed distance between two
  convex outlines by the separating-axis theorem (> 0 apart, a lower bound of the true distance; < 0
  overlapping, minus the penetration depth).
- :func:`view_projection` rebuilds the head camera's matrix exactly as pybullet's ``computeViewMatrix`` and
  ``computeProjectionMatrixFOV`` do for ``camera.CameraConfig`` (a right-handed look-at; an OpenGL
  perspective), so :func:`project` gives the pixels of ``camera.Camera.project`` (checked in
  ``tests/env/test_procedural.py``).
- :func:`segment_hits_prism` and :func:`segment_distance` test a ray from the eye against an object's solid
  (its footprint extruded to its height) and against the arm's links (capsules along :func:`arm_points`).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np

from selfdisc_gym.camera import CameraConfig
from selfdisc_gym.robot import FOREARM_LENGTH, HAND_LENGTH, SHOULDER, UPPER_ARM_LENGTH

#: Sides of the polygon standing for a disc (circumscribed, so it never under-states an extent).
DISC_SIDES = 24


def footprint(shape: str, size: tuple[float, ...], xy: tuple[float, float], yaw: float) -> np.ndarray:
    """Outline (N, 2) on the table, counter-clockwise, of an object of ``shape`` and ``size`` at ``xy``."""
    if shape in ("box", "truck"):
        hx, hy = size[0], size[1]
        local = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]])
        c, s = math.cos(yaw), math.sin(yaw)
        pts = local @ np.array([[c, s], [-s, c]])
    else:
        r = size[0] / math.cos(math.pi / DISC_SIDES)
        ang = np.arange(DISC_SIDES) * (2 * math.pi / DISC_SIDES)
        pts = np.column_stack([r * np.cos(ang), r * np.sin(ang)])
    return pts + np.asarray(xy, dtype=float)


def edge_normals(poly: np.ndarray) -> np.ndarray:
    """Outward unit normals (N, 2) of the edges of a counter-clockwise convex outline (edge k: vertex k to k+1)."""
    edges = np.concatenate([poly[1:], poly[:1]]) - poly
    n = np.column_stack([edges[:, 1], -edges[:, 0]])
    return n / np.sqrt((n * n).sum(axis=1))[:, None]


def footprint_gap(
    a: np.ndarray, b: np.ndarray, normals_a: np.ndarray | None = None, normals_b: np.ndarray | None = None
) -> float:
    """Signed gap (m) between convex outlines ``a`` and ``b``: > 0 apart, <= 0 touching or overlapping.

    ``normals_a`` / ``normals_b``: their :func:`edge_normals`, when the caller keeps them.
    """
    na = edge_normals(a) if normals_a is None else normals_a
    nb = edge_normals(b) if normals_b is None else normals_b
    axes = np.concatenate([na, nb])
    pa, pb = axes @ a.T, axes @ b.T
    gaps = np.maximum(pb.min(axis=1) - pa.max(axis=1), pa.min(axis=1) - pb.max(axis=1))
    return float(gaps.max())


def bounding_radius(poly: np.ndarray, centre: tuple[float, float]) -> float:
    """Largest distance (m) from ``centre`` to a vertex of ``poly``."""
    return float(np.max(np.hypot(poly[:, 0] - centre[0], poly[:, 1] - centre[1])))


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise) of 2-D points (Andrew's monotone chain)."""
    pts = sorted({(float(x), float(y)) for x, y in points})
    if len(pts) < 3:
        return np.array(pts)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2:
                (ox, oy), (ax, ay) = out[-2], out[-1]
                if (ax - ox) * (p[1] - oy) - (ay - oy) * (p[0] - ox) > 1e-15:
                    break
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


# ---------------------------------------------------------------- the head camera without pybullet
def view_projection(config: CameraConfig | None = None) -> np.ndarray:
    """The 4x4 view-projection matrix of the head camera (pybullet's look-at and FOV perspective)."""
    return _view_projection(config or CameraConfig()).copy()


@functools.lru_cache(maxsize=16)
def _view_projection(c: CameraConfig) -> np.ndarray:
    eye, target = np.array(c.eye, dtype=float), np.array(c.target, dtype=float)
    f = (target - eye) / np.linalg.norm(target - eye)
    s = np.cross(f, [0.0, 0.0, 1.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    y_scale = 1.0 / math.tan(math.radians(c.fov_deg) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = y_scale / (c.width / c.height), y_scale
    proj[2, 2], proj[2, 3] = (c.far + c.near) / (c.near - c.far), 2.0 * c.far * c.near / (c.near - c.far)
    proj[3, 2] = -1.0
    return proj @ view


def project(points: np.ndarray, config: CameraConfig | None = None) -> np.ndarray:
    """Pixels (u column, v row) of world points (N, 3) in the head camera; as ``camera.Camera.project``."""
    c = config or CameraConfig()
    m = _view_projection(c)
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    clip = pts @ m[:, :3].T + m[:, 3]
    w = np.where(np.abs(clip[:, 3]) < 1e-9, 1e-9, clip[:, 3])
    return np.column_stack([(clip[:, 0] / w + 1.0) * 0.5 * c.width, (1.0 - clip[:, 1] / w) * 0.5 * c.height])


# ---------------------------------------------------------------- rays
def segment_hits_prism(
    start: np.ndarray, end: np.ndarray, poly: np.ndarray, z0: float, z1: float, normals: np.ndarray | None = None
) -> bool:
    """Whether the segment ``start``-``end`` (world, 3-D) passes through the vertical prism of ``poly``.

    Cyrus-Beck clipping of the segment's parameter interval by the two horizontal planes z0, z1 and by
    the half-planes of the convex outline's edges (``poly`` counter-clockwise, world x, y; ``normals``
    its :func:`edge_normals` when the caller keeps them).
    """
    d = end - start
    lo, hi = 0.0, 1.0
    # each constraint n . (start + t d) <= offset bounds t from one side: z >= z0, z <= z1, then the edges
    for bound, sign in ((z0, -1.0), (z1, 1.0)):
        num, den = sign * (bound - start[2]), sign * d[2]
        if abs(den) < 1e-12:
            if num < 0:
                return False
        elif den > 0:
            hi = min(hi, num / den)
        else:
            lo = max(lo, num / den)
    if lo > hi:
        return False
    n = edge_normals(poly) if normals is None else normals
    nums = (n * (poly - start[:2])).sum(axis=1)
    dens = n @ d[:2]
    flat = np.abs(dens) < 1e-12
    if np.any(flat & (nums < 0)):
        return False
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = nums / dens
    up, down = ~flat & (dens > 0), ~flat & (dens < 0)
    if up.any():
        hi = min(hi, float(ratio[up].min()))
    if down.any():
        lo = max(lo, float(ratio[down].max()))
    return lo <= hi


def _clamp(v: float) -> float:
    return 0.0 if v < 0.0 else 1.0 if v > 1.0 else v


def segment_distance(p0: Any, p1: Any, q0: Any, q1: Any) -> float:
    """Smallest distance (m) between the segments p0-p1 and q0-q1 (3-D; closest points after Ericson)."""
    d1 = [float(p1[k]) - float(p0[k]) for k in range(3)]
    d2 = [float(q1[k]) - float(q0[k]) for k in range(3)]
    r = [float(p0[k]) - float(q0[k]) for k in range(3)]

    def dot(u: list[float], v: list[float]) -> float:
        return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]

    a, e, f, c, b = dot(d1, d1), dot(d2, d2), dot(d2, r), dot(d1, r), dot(d1, d2)
    denom = a * e - b * b
    s = _clamp((b * f - c * e) / denom) if denom > 1e-12 else 0.0
    t = (b * s + f) / e if e > 1e-12 else 0.0
    if t < 0.0 or t > 1.0:
        t = _clamp(t)
        s = _clamp((b * t - c) / a) if a > 1e-12 else 0.0
    return math.sqrt(sum((r[k] + d1[k] * s - d2[k] * t) ** 2 for k in range(3)))


def arm_points(q: np.ndarray) -> np.ndarray:
    """Shoulder, elbow, wrist centre and hand tip (4, 3), world, for joint angles ``q`` (wrist 2 at zero).

    The same planar chain as ``robot.hand_tip_fk``: each link pitched below the horizontal by the sum of
    the lift, elbow and wrist-1 angles, in the vertical plane turned by the pan.
    """
    pan, lift, elbow, wrist_1 = (float(v) for v in q[:4])
    out, horiz, drop = [SHOULDER.astype(float)], 0.0, 0.0
    for length, pitch in (
        (UPPER_ARM_LENGTH, lift),
        (FOREARM_LENGTH, lift + elbow),
        (HAND_LENGTH, lift + elbow + wrist_1),
    ):
        horiz += length * math.cos(pitch)
        drop += length * math.sin(pitch)
        out.append(SHOULDER + np.array([horiz * math.cos(pan), horiz * math.sin(pan), -drop]))
    return np.array(out)
