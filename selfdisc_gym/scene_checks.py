"""The checks of a suite scene's layout: objects apart, visible from the head camera, reachable by the hand.

:func:`layout_problems` lists what keeps a scene from being a suite scene (``procedural.py`` redraws
until the list is empty); the geometry is ``scene_geometry.py``'s, numpy only:

- *apart*: footprints at least ``GAP`` apart, except neighbours in one chain (names ending in
  ``(chain N)``), which touch (within ``specs.OVERLAP_TOLERANCE``); a sticker's footprint is its
  whole printed drawing (a box's base and its top as seen from the eye).
- *visible*: the object's outline, at the table and at its top, projects inside the default 160x120
  image with an ``IMAGE_MARGIN_PX`` margin (``scene_geometry.project``, pybullet's own camera
  matrices), and the rays from the eye to its top's centre and to at least ``MIN_VISIBLE_FRACTION`` of
  eight points on its top pass no taller object (its footprint's prism) and no link of the arm at home
  (capsules of radius ``ARM_RADIUS``, which covers the home pose's jitter).
- *reachable*: one of its four push starts (``push_starts``: the hand's tip ``HAND_CLEARANCE`` beyond
  the outline along the table's +-x or +-y, ``PUSH_HEIGHT`` above the table) lies on the table, is
  reached by ``robot.hand_down_ik`` within ``IK_TOLERANCE`` (checked by ``robot.hand_tip_fk``) with
  every joint inside its limits, and leaves the hand (a disc of radius ``HAND_RADIUS``) 5 mm clear of
  every other solid object.
"""

from __future__ import annotations

import math
import re
from typing import Any

import numpy as np

from selfdisc_gym.camera import EYE
from selfdisc_gym.robot import HOME, JOINT_LOWER, JOINT_UPPER, hand_down_ik, hand_tip_fk
from selfdisc_gym.scene_geometry import (
    arm_points,
    bounding_radius,
    convex_hull,
    edge_normals,
    footprint,
    footprint_gap,
    project,
    segment_distance,
    segment_hits_prism,
)
from selfdisc_gym.specs import OVERLAP_TOLERANCE, TABLE_CENTER, TABLE_HALF, TABLE_TOP, ObjectSpec, validate_scene

GAP = 0.015  # m, least gap between the footprints of two objects that are not in one chain
CHAIN_GAP = 0.001  # m, between neighbours of a chain: touching
IMAGE_MARGIN_PX = 4.0  # pixels of the default 160x120 image an object keeps from the border
MIN_VISIBLE_FRACTION = 0.75  # of the points sampled on an object's top that the eye must see
ARM_RADIUS = 0.10  # m, capsule around the home pose's links: 4.5 cm half-thickness + the home jitter
PUSH_HEIGHT = 0.02  # m, the hand's tip above the table at a push start
HAND_CLEARANCE = 0.045  # m, from an object's outline to the hand's centre at a push start
HAND_RADIUS = 0.04  # m, the paddle hand's half-width: the disc kept clear at a push start
IK_TOLERANCE = 0.005  # m, how close hand_tip_fk(hand_down_ik(p)) must come to p
_CHAIN = re.compile(r"\(chain (\d+)\)")


def chain_of(name: str) -> int | None:
    """The chain number in an object's name (``"red box (chain 2)"`` -> 2), None if it is in no chain."""
    m = _CHAIN.search(name)
    return int(m.group(1)) if m else None


class Body:
    """One validated object with what the checks need: outlines, height, chain, the points the eye must see."""

    def __init__(self, spec: ObjectSpec) -> None:
        self.spec = spec
        self.solid = spec.kind != "sticker"
        self.height = spec.height if self.solid else 0.0
        self.outline = footprint(spec.shape, spec.size, spec.xy, spec.yaw)  # table frame
        self.extent = self.outline if self.solid else _drawing(spec)  # a sticker covers its drawing
        self.extent_normals = edge_normals(self.extent)
        self.outline_normals = edge_normals(self.outline)
        self.radius = bounding_radius(self.extent, spec.xy)
        self.chain = chain_of(spec.name)
        offset = np.array(TABLE_CENTER)
        self.world = self.outline + offset
        z = TABLE_TOP + max(self.height, 0.001)
        ring = self.extent[:: max(1, len(self.extent) // 8)]
        centre = self.extent.mean(axis=0) if not self.solid else np.array(spec.xy)
        top = centre + 0.6 * (ring - centre)
        self.samples = np.column_stack([np.vstack([centre, top]) + offset, np.full(len(top) + 1, z)])
        ext = self.extent + offset
        self.corners = np.vstack([np.column_stack([ext, np.full(len(ext), zz)]) for zz in (TABLE_TOP, z)])


def _drawing(spec: ObjectSpec) -> np.ndarray:
    """Table-frame outline of a sticker's print: a box's base and top as seen from the eye, or a disc."""
    base = footprint(spec.shape, spec.size, spec.xy, spec.yaw)
    if spec.shape != "box":
        return base
    eye = np.array(EYE)
    top = np.column_stack([base + TABLE_CENTER, np.full(4, TABLE_TOP + 2 * spec.size[2])])
    t = (eye[2] - TABLE_TOP) / (eye[2] - top[:, 2])
    shadow = eye[:2] + t[:, None] * (top[:, :2] - eye[:2]) - TABLE_CENTER
    return convex_hull(np.vstack([base, shadow]))


def push_starts(spec: ObjectSpec) -> np.ndarray:
    """The four push starts beside an object (4, 3), world: the hand's tip beyond its outline along +-x, +-y."""
    outline = footprint(spec.shape, spec.size, spec.xy, spec.yaw) - spec.xy
    out = []
    for u in ((1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)):
        reach = float(np.max(outline @ np.array(u))) + HAND_CLEARANCE
        out.append(
            [
                TABLE_CENTER[0] + spec.xy[0] + reach * u[0],
                TABLE_CENTER[1] + spec.xy[1] + reach * u[1],
                TABLE_TOP + PUSH_HEIGHT,
            ]
        )
    return np.array(out)


def ik_reaches(point: np.ndarray) -> bool:
    """Whether the hand-down IK puts the hand's tip within ``IK_TOLERANCE`` of ``point`` inside the limits."""
    q = hand_down_ik(float(point[0]), float(point[1]), float(point[2]))
    inside = bool(np.all(q > JOINT_LOWER + 1e-6) and np.all(q < JOINT_UPPER - 1e-6))
    return inside and float(np.linalg.norm(hand_tip_fk(q) - point)) <= IK_TOLERANCE


_ARM = arm_points(HOME).tolist()
_ARM_LINKS = [(_ARM[k], _ARM[k + 1]) for k in range(len(_ARM) - 1)]  # the home pose's links (world)


def _visible_fraction(body: Body, others: list[Body]) -> tuple[bool, float]:
    """(is the top's centre seen, fraction of its samples seen) from the eye past the others and the arm."""
    eye = np.array(EYE)
    seen = []
    for p in body.samples:
        end = eye + (1.0 - 1e-6) * (p - eye)
        hit = any(segment_distance(eye, end, a, b) < ARM_RADIUS for a, b in _ARM_LINKS)
        for o in others:
            if hit:
                break
            top = TABLE_TOP + o.height
            if not o.solid or p[2] >= top:
                continue
            # the part of the ray below the occluder's top runs from xy(t1) to p's xy: skip if it stays clear
            t1 = (eye[2] - top) / (eye[2] - p[2])
            x1, y1 = eye[0] + t1 * (p[0] - eye[0]), eye[1] + t1 * (p[1] - eye[1])
            cx, cy = o.spec.xy[0] + TABLE_CENTER[0], o.spec.xy[1] + TABLE_CENTER[1]
            if min(x1, p[0]) > cx + o.radius or max(x1, p[0]) < cx - o.radius:
                continue
            if min(y1, p[1]) > cy + o.radius or max(y1, p[1]) < cy - o.radius:
                continue
            hit = segment_hits_prism(eye, end, o.world, TABLE_TOP, top, o.outline_normals)
        seen.append(not hit)
    return seen[0], float(np.mean(seen))


def problems_of(bodies: list[Body], require_movable: bool = True) -> list[str]:
    """The problems of a layout of checked objects (see the module docstring); empty when it passes."""
    problems = []
    lo, hi = IMAGE_MARGIN_PX, np.array([160.0, 120.0]) - IMAGE_MARGIN_PX
    for i, b in enumerate(bodies):
        name = b.spec.name
        for j in range(i + 1, len(bodies)):
            o = bodies[j]
            same_chain = b.chain is not None and b.chain == o.chain
            need = -OVERLAP_TOLERANCE if same_chain else GAP
            if math.dist(b.spec.xy, o.spec.xy) < b.radius + o.radius + need:
                gap = footprint_gap(b.extent, o.extent, b.extent_normals, o.extent_normals)
                if gap < need:
                    problems.append(
                        f"{name!r} and {o.spec.name!r} are {gap * 1000:.1f} mm apart (at least {need * 1000:.0f})"
                    )
        uv = project(b.corners)
        if np.any(uv < lo) or np.any(uv > hi):
            problems.append(f"{name!r} leaves the image (margin {IMAGE_MARGIN_PX:g} px)")
            continue
        others = [o for o in bodies if o is not b]
        centre_seen, fraction = _visible_fraction(b, others)
        if not centre_seen or fraction < MIN_VISIBLE_FRACTION:
            problems.append(f"{name!r} is hidden from the eye ({fraction:.0%} of its top seen)")
        free = []
        for s in push_starts(b.spec):
            x, y = s[0] - TABLE_CENTER[0], s[1] - TABLE_CENTER[1]
            near = [o for o in others if o.solid and math.dist((x, y), o.spec.xy) < HAND_RADIUS + o.radius + 0.01]
            hand = footprint("cylinder", (HAND_RADIUS,), (x, y), 0.0)
            clear = all(footprint_gap(hand, o.outline, None, o.outline_normals) > 0.005 for o in near)
            on_table = abs(x) < TABLE_HALF[0] - 0.03 and abs(y) < TABLE_HALF[1] - 0.03
            free.append(clear and on_table and ik_reaches(s))
        if not any(free):
            problems.append(f"{name!r} has no reachable, clear push start")
    if require_movable and not any(b.spec.kind == "movable" for b in bodies):
        problems.append("no movable object")
    return problems


def layout_problems(specs: list[Any]) -> list[str]:
    """What keeps a scene (specs, validated first) from being a suite scene: apart, visible, reachable, a movable."""
    return problems_of([Body(s) for s in validate_scene(specs)])
