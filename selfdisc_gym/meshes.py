"""Low-polygon visual meshes (vertices and triangle indices) for objects built in code.

TinyRenderer's cost follows the triangle count, and pybullet's own cylinder and sphere visuals are
finely tessellated; these few-segment meshes keep a frame cheap. Collision shapes stay pybullet's exact
primitives. Triangles are wound counter-clockwise seen from outside.

pybullet's ``createVisualShape(GEOM_MESH, vertices=..., indices=...)`` keeps two references to the
vertex list, to every vertex in it and to the index list it is given, and never releases them: a fresh
mesh per reset leaks about 4 kB. :class:`MeshUploader` hands pybullet the same Python lists every time
(one vertex buffer per vertex count, refilled in place with the very same values, and index lists
interned by content), so the leaked references pin a bounded set of lists and memory stays flat.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

Mesh = tuple[list[list[float]], list[int]]


class MeshUploader:
    """Creates mesh visual shapes in one pybullet client through reused argument lists.

    One uploader per client (per env): the buffers are refilled before each call, so two threads must
    not share one. The numbers passed are the mesh's own, so the shapes are identical to passing the
    mesh directly.
    """

    def __init__(self) -> None:
        self._vertex_buffers: dict[int, list[list[float]]] = {}
        self._index_lists: dict[tuple[int, ...], list[int]] = {}

    def visual(self, c: Any, mesh: tuple[Sequence[Sequence[float]], Sequence[int]], **kwargs: Any) -> int:
        """``c.createVisualShape(GEOM_MESH, ...)`` of ``mesh`` (vertices, indices); returns the shape id."""
        verts, idx = mesh
        buf = self._vertex_buffers.get(len(verts))
        if buf is None:
            buf = self._vertex_buffers[len(verts)] = [[0.0, 0.0, 0.0] for _ in verts]
        for row, v in zip(buf, verts, strict=True):
            row[:] = v  # same list object, the mesh's own numbers
        key = tuple(int(i) for i in idx)
        indices = self._index_lists.setdefault(key, list(key))
        return int(c.createVisualShape(c.GEOM_MESH, vertices=buf, indices=indices, **kwargs))

    @property
    def n_buffers(self) -> int:
        """How many distinct vertex buffers and index lists are held (bounded by the mesh kinds)."""
        return len(self._vertex_buffers) + len(self._index_lists)


def cylinder(radius: float, height: float, segments: int = 10) -> Mesh:
    """A closed prism of ``segments`` sides about z, centred at the origin."""
    ang = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    ring = np.c_[radius * np.cos(ang), radius * np.sin(ang)]
    verts = [[x, y, -height / 2] for x, y in ring] + [[x, y, height / 2] for x, y in ring]
    verts += [[0.0, 0.0, -height / 2], [0.0, 0.0, height / 2]]
    n = segments
    idx: list[int] = []
    for i in range(n):
        j = (i + 1) % n
        idx += [i, j, n + j, i, n + j, n + i]  # side
        idx += [2 * n, j, i]  # bottom
        idx += [2 * n + 1, n + i, n + j]  # top
    return verts, idx


def sphere(radius: float) -> Mesh:
    """An icosphere of one subdivision (80 triangles)."""
    t = (1.0 + 5.0**0.5) / 2.0
    v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]]  # fmt: skip
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]  # fmt: skip
    verts = [list(np.asarray(p, float) / np.linalg.norm(p)) for p in v]
    cache: dict[tuple[int, int], int] = {}

    def mid(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in cache:
            m = (np.asarray(verts[a]) + np.asarray(verts[b])) / 2.0
            verts.append(list(m / np.linalg.norm(m)))
            cache[key] = len(verts) - 1
        return cache[key]

    idx: list[int] = []
    for a, b, c in faces:
        ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
        idx += [a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca]
    return [[radius * x for x in p] for p in verts], idx


def flat_polygon(points: np.ndarray, z: float = 0.0) -> Mesh:
    """A flat convex polygon (N, 2) at height ``z``, facing up (a fan of triangles)."""
    pts = np.asarray(points, dtype=float)
    centre = pts.mean(axis=0)
    order = np.argsort(np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0]))  # counter-clockwise
    pts = pts[order]
    verts = [[float(x), float(y), z] for x, y in pts]
    idx: list[int] = []
    for i in range(1, len(pts) - 1):
        idx += [0, i, i + 1]
    return verts, idx
