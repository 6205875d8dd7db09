"""Build the table, the floor and the objects of a scene in a pybullet world.

Movable objects are dynamic rigid bodies (mass from the spec; maximal coordinates, which cost the
solver about half of a one-link multibody), fixed objects are static bodies (mass 0), a
sticker is a static 1 mm plate whose visual is the perspective drawing of the shape as seen from the
head camera (see specs.py). The truck is a chassis with cabin, cargo bed and four wheels, one rigid
body of fixed-joint links so each part keeps its colour. Visuals are low-polygon meshes (meshes.py).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from selfdisc_gym import meshes
from selfdisc_gym.specs import FLOOR_RGBA, TABLE_CENTER, TABLE_HALF, TABLE_RGBA, TABLE_TOP, ObjectSpec, table_to_world

_TABLE_FRICTION = 0.8  # lateral friction coefficient of the table (pybullet multiplies the two bodies')
_OBJECT_FRICTION = 0.6  # ... of the objects: 0.48 combined, wood on plastic
_TABLE_THICK = 0.02  # m, half-thickness of the table top


def build_stage(c: Any, group: int, mask: int) -> tuple[int, int]:
    """Floor and table (static boxes); returns their body ids."""
    floor_half = [2.0, 2.0, 0.01]
    floor = c.createMultiBody(
        0,
        c.createCollisionShape(c.GEOM_BOX, halfExtents=floor_half),
        c.createVisualShape(c.GEOM_BOX, halfExtents=floor_half, rgbaColor=list(FLOOR_RGBA)),
        [0.5, 0.0, -0.01],
        useMaximalCoordinates=True,
    )
    half = [TABLE_HALF[0], TABLE_HALF[1], _TABLE_THICK]
    table = c.createMultiBody(
        0,
        c.createCollisionShape(c.GEOM_BOX, halfExtents=half),
        c.createVisualShape(c.GEOM_BOX, halfExtents=half, rgbaColor=list(TABLE_RGBA)),
        [TABLE_CENTER[0], TABLE_CENTER[1], TABLE_TOP - _TABLE_THICK],
        useMaximalCoordinates=True,
    )
    for body in (floor, table):
        c.setCollisionFilterGroupMask(body, -1, group, mask)
        c.changeDynamics(body, -1, lateralFriction=_TABLE_FRICTION)
    return floor, table


def _visual(c: Any, shape: str, size: tuple[float, ...], rgba: list[float], uploader: meshes.MeshUploader) -> int:
    if shape == "box":
        return c.createVisualShape(c.GEOM_BOX, halfExtents=list(size), rgbaColor=rgba)
    mesh = meshes.cylinder(size[0], size[1]) if shape == "cylinder" else meshes.sphere(size[0])
    return uploader.visual(c, mesh, rgbaColor=rgba)


def _collision(c: Any, shape: str, size: tuple[float, ...]) -> int:
    if shape == "box":
        return c.createCollisionShape(c.GEOM_BOX, halfExtents=list(size))
    if shape == "cylinder":
        return c.createCollisionShape(c.GEOM_CYLINDER, radius=size[0], height=size[1])
    return c.createCollisionShape(c.GEOM_SPHERE, radius=size[0])


def _shade(rgba: tuple[float, ...], factor: float) -> list[float]:
    return [min(1.0, rgba[0] * factor), min(1.0, rgba[1] * factor), min(1.0, rgba[2] * factor), rgba[3]]


def _yaw_quat(c: Any, yaw: float) -> list[float]:
    return list(c.getQuaternionFromEuler([0.0, 0.0, yaw]))


def _build_truck(c: Any, spec: ObjectSpec, pos: list[float], uploader: meshes.MeshUploader) -> int:
    """Chassis, cabin, cargo bed and four wheels in the spec's bounding box (half-extents hx, hy, hz)."""
    hx, hy, hz = spec.size
    wheel_r = 0.25 * hz
    chassis = [hx, 0.85 * hy, 0.2 * hz]
    chassis_z = -hz + 2 * wheel_r + chassis[2]  # relative to the body's centre
    cabin = [0.3 * hx, 0.8 * hy, 0.5 * hz]
    cargo = [0.55 * hx, 0.85 * hy, 0.25 * hz]
    dark = [0.1, 0.1, 0.1, 1.0]
    body_rgba = list(spec.rgba)
    parts = [  # (visual, collision, position relative to the body centre)
        (c.createVisualShape(c.GEOM_BOX, halfExtents=cabin, rgbaColor=_shade(spec.rgba, 1.2)),
         c.createCollisionShape(c.GEOM_BOX, halfExtents=cabin),
         [hx - cabin[0], 0.0, chassis_z + chassis[2] + cabin[2]]),
        (c.createVisualShape(c.GEOM_BOX, halfExtents=cargo, rgbaColor=_shade(spec.rgba, 0.7)),
         c.createCollisionShape(c.GEOM_BOX, halfExtents=cargo),
         [-hx + cargo[0], 0.0, chassis_z + chassis[2] + cargo[2]]),
    ]  # fmt: skip
    wheel_vis = uploader.visual(c, meshes.cylinder(wheel_r, 0.3 * hy, segments=8), rgbaColor=dark)
    roll = c.getQuaternionFromEuler([np.pi / 2, 0.0, 0.0])
    for sx in (-0.65, 0.65):
        for sy in (-1.0, 1.0):
            parts.append((wheel_vis, -1, [sx * hx, sy * (hy - 0.15 * hy), -hz + wheel_r]))
    n = len(parts)
    m = spec.mass if spec.kind == "movable" else 0.0
    # the chassis box carries the collision down to the table: its shape spans the wheels' height
    base_col = c.createCollisionShape(
        c.GEOM_BOX,
        halfExtents=[hx, hy, wheel_r + chassis[2]],
        collisionFramePosition=[0, 0, -hz + wheel_r + chassis[2]],
    )
    base_vis = c.createVisualShape(
        c.GEOM_BOX, halfExtents=chassis, rgbaColor=body_rgba, visualFramePosition=[0, 0, chassis_z]
    )
    return c.createMultiBody(
        baseMass=m * 0.5,
        baseCollisionShapeIndex=base_col,
        baseVisualShapeIndex=base_vis,
        basePosition=pos,
        baseOrientation=_yaw_quat(c, spec.yaw),
        baseInertialFramePosition=[0, 0, -hz + wheel_r + chassis[2]],
        linkMasses=[m * 0.2, m * 0.2] + [m * 0.025] * (n - 2),
        linkCollisionShapeIndices=[p[1] for p in parts],
        linkVisualShapeIndices=[p[0] for p in parts],
        linkPositions=[p[2] for p in parts],
        linkOrientations=[[0, 0, 0, 1]] * 2 + [list(roll)] * (n - 2),
        linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=[0] * n,
        linkJointTypes=[c.JOINT_FIXED] * n,
        linkJointAxis=[[0, 0, 1]] * n,
    )


def _sticker_faces(spec: ObjectSpec, eye: np.ndarray, centre: np.ndarray) -> list[tuple[np.ndarray, float]]:
    """Faces of the printed drawing: (polygon in the sticker's frame, shade), projected from ``eye``.

    The virtual object (a box with the spec's half-extents standing at the sticker's place) is
    projected along the camera's rays onto the table plane, so from the eye the print covers exactly
    the pixels the real box would, its top, front and side in three shades.
    """
    if spec.shape != "box":
        ang = np.linspace(0, 2 * np.pi, 12, endpoint=False)
        r = spec.size[0]
        return [(np.c_[r * np.cos(ang), r * np.sin(ang)], 1.0)]
    hx, hy, hz = spec.size
    cy, sy = np.cos(spec.yaw), np.sin(spec.yaw)
    rot = np.array([[cy, -sy], [sy, cy]])

    def corner(x: float, y: float, z: float) -> np.ndarray:
        return np.r_[centre[:2] + rot @ [x, y], TABLE_TOP + z]

    def to_table(p: np.ndarray) -> np.ndarray:
        t = (eye[2] - TABLE_TOP) / (eye[2] - p[2])
        q = eye + t * (p - eye)
        return rot.T @ (q[:2] - centre[:2])  # back into the sticker's (yawed) frame

    top = [corner(sx * hx, sy_ * hy, 2 * hz) for sx, sy_ in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    faces = [(np.array([to_table(p) for p in top]), 1.0)]
    to_eye = rot.T @ (eye[:2] - centre[:2])
    # side faces whose outward normal points towards the eye are visible
    for axis, sign in ((0, 1), (0, -1), (1, 1), (1, -1)):
        if sign * to_eye[axis] <= (hx, hy)[axis]:
            continue
        pts = []
        for s in (-1, 1):
            for z in (0.0, 2 * hz):
                xy = [0.0, 0.0]
                xy[axis] = sign * (hx, hy)[axis]
                xy[1 - axis] = s * (hy, hx)[axis]
                pts.append(to_table(corner(xy[0], xy[1], z)))
        faces.append((np.array(pts), 0.75 if axis == 0 else 0.5))
    return faces


def _build_sticker(c: Any, spec: ObjectSpec, eye: np.ndarray, uploader: meshes.MeshUploader) -> int:
    wx, wy = table_to_world(spec.xy)
    centre = np.array([wx, wy, TABLE_TOP])
    faces = _sticker_faces(spec, eye, centre)
    allpts = np.vstack([f[0] for f in faces])
    lo, hi = allpts.min(axis=0), allpts.max(axis=0)
    thick = 0.0005
    col = c.createCollisionShape(
        c.GEOM_BOX, halfExtents=[*((hi - lo) / 2), thick], collisionFramePosition=[*((hi + lo) / 2), 0]
    )
    visuals = []
    for k, (poly, shade) in enumerate(faces):
        mesh = meshes.flat_polygon(poly, z=thick * (1.2 + 0.2 * k))
        visuals.append(uploader.visual(c, mesh, rgbaColor=_shade(spec.rgba, shade)))
    n = len(visuals) - 1
    return c.createMultiBody(
        baseMass=0,
        baseCollisionShapeIndex=col,
        baseVisualShapeIndex=visuals[0],
        basePosition=[wx, wy, TABLE_TOP + thick],
        baseOrientation=_yaw_quat(c, spec.yaw),
        linkMasses=[0.0] * n,
        linkCollisionShapeIndices=[-1] * n,
        linkVisualShapeIndices=visuals[1:],
        linkPositions=[[0, 0, 0]] * n,
        linkOrientations=[[0, 0, 0, 1]] * n,
        linkInertialFramePositions=[[0, 0, 0]] * n,
        linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
        linkParentIndices=[0] * n,
        linkJointTypes=[c.JOINT_FIXED] * n,
        linkJointAxis=[[0, 0, 1]] * n,
    )


def build_object(
    c: Any, spec: ObjectSpec, eye: np.ndarray, group: int, mask: int, uploader: meshes.MeshUploader
) -> int:
    """Create one object body from a validated spec; returns its body id.

    ``uploader`` creates the mesh visuals (one per client, kept across resets; see meshes.py).
    """
    if spec.kind == "sticker":
        uid = _build_sticker(c, spec, eye, uploader)
    else:
        wx, wy = table_to_world(spec.xy)
        pos = [wx, wy, TABLE_TOP + spec.height / 2 + 1e-4]
        if spec.shape == "truck":
            uid = _build_truck(c, spec, pos, uploader)
        else:
            mass = spec.mass if spec.kind == "movable" else 0.0
            uid = c.createMultiBody(
                mass,
                _collision(c, spec.shape, spec.size),
                _visual(c, spec.shape, spec.size, list(spec.rgba), uploader),
                pos,
                _yaw_quat(c, spec.yaw),
                useMaximalCoordinates=True,  # a plain rigid body: half the solver cost of a one-link multibody
            )
    for link in range(-1, c.getNumJoints(uid)):
        c.setCollisionFilterGroupMask(uid, link, group, mask)
        c.changeDynamics(uid, link, lateralFriction=_OBJECT_FRICTION, rollingFriction=0.0005, spinningFriction=0.001)
    return uid
