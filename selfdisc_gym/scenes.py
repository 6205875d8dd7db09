"""Scenes: the table, object specs and their validation, the named scenes and the procedural suites.

An object spec is a dict: ``shape`` ("box", "cylinder", "sphere", or the composite "truck"), ``size``
(box half-extents [x, y, z]; cylinder [radius, height]; sphere [radius]; truck the half-extents of its
bounding box; each in [0.005, 0.15] m: from a 1 cm bead to a 30 cm box),
``rgba`` (four numbers in [0, 1]), ``xy`` (metres on the table, origin at its centre, x away from
the robot), ``kind`` ("movable", "fixed", "sticker"), optional ``mass`` (kg, in [0.001, 5]: from a
paper clip to what the arm's motors can still push; a mass of 5e-324 kg turns the object's position
NaN in one physics step; movable objects only: giving it to a fixed object or a sticker is an error),
``yaw`` (rad) and ``name`` (1 to 80 printable characters). Numbers must be numbers (not strings or
bools). A "sticker" is printed flat on the table: a box sticker is the perspective drawing of that box
as the head camera would see it (three faces in three shades), so it looks three-dimensional from the
robot's point of view (the paper's illusion, Sec. V-C, Fig. 6); a cylinder or sphere sticker is a flat
disc. :func:`validate_scene` also refuses two objects whose footprints on the table (a box's rotated
rectangle, a disc) overlap by more than ``OVERLAP_TOLERANCE`` (2 mm), naming both; touching is fine.

Named scenes (the paper's Sec. V-B: ten experiments with the same initial layout and different objects,
thirteen movable objects in all): ``paper-1`` ... ``paper-10``. ``paper-8`` is the chain push of the
paper's Fig. 4: two boxes side by side, so pushing one pushes the other. ``paper-1``, ``-3``, ``-5`` and
``-9`` add a fixed object, a distractor that is touched but never moves (not usable). ``illusion`` is a
cube sticker beside a toy truck; ``random`` samples one to five objects from the env's generator.

Procedural suites (``procedural.py``, which documents the distributions): ``proc-train-<i>`` (i in
0..999), ``proc-val-<i>`` and ``proc-test-<i>`` (0..99), each 2 to 5 objects over ``OBJECT_AREA`` --
movable boxes, cylinders, balls and trucks, fixed blocks and posts, box and disc stickers, chains of
two or three touching movable objects, colours that include look-alikes of the table, the floor and
the arm -- every object apart from the others, visible from the head camera and reachable by the hand.
A suite scene is a pure function of its name (its own generator, seeded from the name; the splits'
seeds are disjoint), so ``reset(seed=...)`` varies only noise, light and the home jitter. Nothing is
tuned or trained on ``proc-test``.

Names: :func:`is_scene_name` (any of the above), :func:`scene_specs` (the specs of a named scene),
:func:`suite_names` (all names of a suite). Scenes from JSON files: ``scene_files.load_scene_file``.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfdisc_gym.scene_geometry import bounding_radius, footprint, footprint_gap

#: Table: centre of its top (world, m), half-extents of the top (m), height of the top surface (m).
TABLE_CENTER = (0.53, 0.12)
TABLE_HALF = (0.33, 0.48)
TABLE_TOP = 0.70
#: Where objects stand (table frame, m): inside the arm's reach and the camera's view.
OBJECT_AREA = ((-0.13, 0.13), (-0.19, 0.19))

SHAPES = {"box": 3, "cylinder": 2, "sphere": 1, "truck": 3}  # shape -> number of size values
KINDS = ("movable", "fixed", "sticker")
_KEYS = {"shape", "size", "rgba", "xy", "kind", "mass", "yaw", "name"}
#: Default mass of a movable object without ``mass`` (kg): a light toy the arm pushes easily.
DEFAULT_MASS = 0.15
_MAX_SIZE = 0.15  # m, largest half-extent / radius / height accepted
_MAX_MASS = 5.0  # kg, heaviest movable object accepted (the arm's motors could not push more)
_MIN_MASS = 0.001  # kg, lightest movable object accepted (a gram: 5e-324 kg turns the object's position NaN)
_MAX_YAW = 100.0  # rad, |yaw| accepted (any angle, written in a sane way)
_MAX_NAME = 80  # characters of an object's name
#: Footprints of two objects may overlap by this much (m) before a scene is refused; touching is fine.
OVERLAP_TOLERANCE = 0.002


@dataclass(frozen=True)
class ObjectSpec:
    """A validated object spec (see the module docstring)."""

    shape: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    xy: tuple[float, float]
    kind: str
    mass: float
    yaw: float
    name: str

    @property
    def height(self) -> float:
        """Height of the object's top above the table (m); a sticker is 1 mm thick."""
        if self.kind == "sticker":
            return 0.001
        if self.shape == "cylinder":
            return self.size[1]
        if self.shape == "sphere":
            return 2 * self.size[0]
        return 2 * self.size[2]

    def to_dict(self) -> dict[str, Any]:
        """The spec as a plain dict that ``validate_spec`` accepts (``mass`` only for a movable object)."""
        out: dict[str, Any] = {
            "shape": self.shape,
            "size": list(self.size),
            "rgba": list(self.rgba),
            "xy": list(self.xy),
        }
        out.update(kind=self.kind, yaw=self.yaw, name=self.name)
        if self.kind == "movable":
            out["mass"] = self.mass
        return out


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, (bool, np.bool_))


def _floats(value: Any, n: int, field: str, index: int, scalar: bool = False) -> tuple[float, ...]:
    """A list / tuple / 1-D array of ``n`` finite numbers (one number alone if n = 1), or with ``scalar``
    exactly one number; strings and bools are refused."""
    items = [value] if n == 1 and _is_number(value) else None if scalar else value
    if isinstance(items, np.ndarray) and items.ndim == 1 and items.dtype.kind in "iuf":
        items = items.tolist()
    what = "a finite number" if scalar else f"{n} finite numbers"
    if not isinstance(items, (list, tuple)) or len(items) != n or not all(_is_number(v) for v in items):
        raise ValueError(f"object {index}: {field!r} must be {what}, got {value!r}")
    out = tuple(float(v) for v in items)
    if not all(math.isfinite(v) for v in out):
        raise ValueError(f"object {index}: {field!r} must be {what}, got {value!r}")
    return out


def _choice(spec: dict[str, Any], field: str, allowed: Any, index: int) -> str:
    value = spec[field]
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"object {index}: {field!r} must be one of {sorted(allowed)}, got {value!r}")
    return value


def validate_spec(spec: Any, index: int = 0) -> ObjectSpec:
    """Check one object spec (a dict, or an ObjectSpec to re-check) and fill its defaults.

    A bad field raises ValueError naming the object's index, the field, the value and what is expected:
    a wrong type (a string or a bool where numbers go, a list where a name goes), a wrong count, NaN or
    inf, a value out of range, ``mass`` on a fixed object or a sticker (they have none), an unknown field.
    """
    if isinstance(spec, ObjectSpec):
        spec = spec.to_dict()
    if not isinstance(spec, dict):
        raise ValueError(f"object {index}: an object spec must be a dict, got {type(spec).__name__}")
    if not all(isinstance(k, str) for k in spec):
        raise ValueError(f"object {index}: field names must be strings, got {sorted(map(repr, spec))}")
    unknown = set(spec) - _KEYS
    if unknown:
        raise ValueError(f"object {index}: unknown field(s) {sorted(unknown)}; expected some of {sorted(_KEYS)}")
    for key in ("shape", "size", "rgba", "xy", "kind"):
        if key not in spec:
            raise ValueError(f"object {index}: missing field {key!r}")
    shape = _choice(spec, "shape", SHAPES, index)
    kind = _choice(spec, "kind", KINDS, index)
    size = _floats(spec["size"], SHAPES[shape], "size", index)
    if min(size) < 0.005 or max(size) > _MAX_SIZE:
        raise ValueError(f"object {index}: 'size' values must lie in [0.005, {_MAX_SIZE}] m, got {list(size)}")
    rgba = _floats(spec["rgba"], 4, "rgba", index)
    if min(rgba) < 0.0 or max(rgba) > 1.0:
        raise ValueError(f"object {index}: 'rgba' values must lie in [0, 1], got {list(rgba)}")
    xy = _floats(spec["xy"], 2, "xy", index)
    if abs(xy[0]) > TABLE_HALF[0] or abs(xy[1]) > TABLE_HALF[1]:
        raise ValueError(
            f"object {index}: 'xy' must lie on the table, |x| <= {TABLE_HALF[0]}, |y| <= {TABLE_HALF[1]}, got {list(xy)}"
        )
    mass = DEFAULT_MASS
    if "mass" in spec:
        if kind != "movable":
            raise ValueError(f"object {index}: 'mass' is for movable objects only; a {kind} object has none")
        (mass,) = _floats(spec["mass"], 1, "mass", index, scalar=True)
        if not _MIN_MASS <= mass <= _MAX_MASS:
            raise ValueError(f"object {index}: 'mass' must lie in [{_MIN_MASS}, {_MAX_MASS}] kg, got {mass}")
    yaw = 0.0
    if "yaw" in spec:
        (yaw,) = _floats(spec["yaw"], 1, "yaw", index, scalar=True)
        if abs(yaw) > _MAX_YAW:
            raise ValueError(f"object {index}: 'yaw' must lie in [-{_MAX_YAW}, {_MAX_YAW}] rad, got {yaw}")
    name = spec.get("name", f"{kind} {shape} {index}")
    if not isinstance(name, str) or not name or len(name) > _MAX_NAME or not name.isprintable():
        raise ValueError(
            f"object {index}: 'name' must be a printable string of 1 to {_MAX_NAME} characters, got {name!r}"
        )
    return ObjectSpec(shape, size, rgba, xy, kind, mass, yaw, name)  # type: ignore[arg-type]


def spec_footprint(spec: ObjectSpec) -> np.ndarray:
    """The object's outline on the table (N, 2), table frame; a sticker's is that of its nominal shape."""
    return footprint(spec.shape, spec.size, spec.xy, spec.yaw)


def check_overlaps(specs: list[ObjectSpec], tolerance: float = OVERLAP_TOLERANCE) -> None:
    """Raise ValueError naming both objects if two footprints overlap by more than ``tolerance`` (m)."""
    prints = [spec_footprint(s) for s in specs]
    radii = [bounding_radius(p, s.xy) for p, s in zip(prints, specs, strict=True)]
    for i in range(len(specs)):
        for j in range(i + 1, len(specs)):
            a, b = specs[i], specs[j]
            if math.hypot(a.xy[0] - b.xy[0], a.xy[1] - b.xy[1]) >= radii[i] + radii[j]:
                continue
            gap = footprint_gap(prints[i], prints[j])
            if gap < -tolerance:
                raise ValueError(
                    f"objects {i} ({a.name!r}) and {j} ({b.name!r}) overlap by {-gap * 1000:.1f} mm on the table "
                    f"(at most {tolerance * 1000:.0f} mm allowed; move them apart: touching is fine)"
                )


def validate_scene(specs: Any) -> list[ObjectSpec]:
    """Validate a list of object specs (at most 20, none overlapping another, see ``check_overlaps``)."""
    if not isinstance(specs, (list, tuple)):
        raise ValueError(f"a scene must be a scene name or a list of object specs, got {type(specs).__name__}")
    if len(specs) > 20:
        raise ValueError(f"a scene holds at most 20 objects, got {len(specs)}")
    out = [validate_spec(s, i) for i, s in enumerate(specs)]
    check_overlaps(out)
    return out


# One initial layout for the ten experiments (table frame, m): the main object in front of the hand's
# resting place, a second spot to its right (from the robot), and the fixed distractor at the far right.
_A = (0.0, 0.05)
_A_NEIGHBOUR = (0.0, _A[1] - 0.068)  # beside A: two 6 cm boxes 8 mm apart (paper-8, the chain push)
_C = (0.02, -0.12)
_F = (0.10, 0.16)

_RED, _GREEN, _BLUE = (0.85, 0.15, 0.12, 1.0), (0.15, 0.65, 0.2, 1.0), (0.15, 0.3, 0.85, 1.0)
_YELLOW, _ORANGE, _PURPLE = (0.95, 0.85, 0.1, 1.0), (0.95, 0.5, 0.1, 1.0), (0.55, 0.2, 0.7, 1.0)
_CYAN, _MAGENTA, _WHITE = (0.1, 0.8, 0.85, 1.0), (0.9, 0.2, 0.6, 1.0), (0.95, 0.95, 0.92, 1.0)
_TEAL, _PINK, _GREY, _BROWN = (0.0, 0.5, 0.5, 1.0), (1.0, 0.6, 0.7, 1.0), (0.4, 0.4, 0.42, 1.0), (0.45, 0.3, 0.15, 1.0)


def _obj(name: str, shape: str, size: tuple[float, ...], rgba: tuple[float, ...], xy: tuple[float, float],
         kind: str = "movable", **extra: float) -> dict[str, Any]:  # fmt: skip
    return {"name": name, "shape": shape, "size": list(size), "rgba": list(rgba), "xy": list(xy), "kind": kind, **extra}


_FIXED_BLOCK = _obj("grey block", "box", (0.04, 0.04, 0.05), _GREY, _F, "fixed")
PAPER_SCENES: dict[str, list[dict[str, Any]]] = {
    "paper-1": [_obj("red box", "box", (0.03, 0.03, 0.04), _RED, _A), _FIXED_BLOCK],
    "paper-2": [_obj("green can", "cylinder", (0.03, 0.09), _GREEN, _A)],
    "paper-3": [_obj("blue ball", "sphere", (0.035,), _BLUE, _A, mass=0.1),
                _obj("brown crate", "box", (0.05, 0.035, 0.04), _BROWN, _F, "fixed")],
    "paper-4": [_obj("yellow brick", "box", (0.05, 0.03, 0.03), _YELLOW, _A, yaw=0.3)],
    "paper-5": [_obj("orange tin", "cylinder", (0.04, 0.06), _ORANGE, _A),
                _obj("grey post", "cylinder", (0.03, 0.12), _GREY, _F, "fixed")],
    "paper-6": [_obj("purple tower", "box", (0.025, 0.025, 0.06), _PURPLE, _A)],
    "paper-7": [_obj("cyan ball", "sphere", (0.03,), _CYAN, _A, mass=0.08)],
    "paper-8": [_obj("red cube", "box", (0.03, 0.03, 0.03), _RED, _A),
                _obj("green cube", "box", (0.03, 0.03, 0.03), _GREEN, _A_NEIGHBOUR)],
    "paper-9": [_obj("magenta can", "cylinder", (0.03, 0.08), _MAGENTA, _A),
                _obj("white box", "box", (0.035, 0.03, 0.035), _WHITE, _C), _FIXED_BLOCK],
    "paper-10": [_obj("teal box", "box", (0.03, 0.04, 0.035), _TEAL, _A),
                 _obj("pink ball", "sphere", (0.035,), _PINK, _C, mass=0.1)],
}  # fmt: skip

ILLUSION_SCENE: list[dict[str, Any]] = [
    _obj("sticker", "box", (0.035, 0.035, 0.035), (0.9, 0.45, 0.1, 1.0), (0.0, -0.09), "sticker"),
    _obj("truck", "truck", (0.065, 0.035, 0.04), (0.8, 0.15, 0.1, 1.0), (0.0, 0.07), mass=0.2),
]

#: The paper's ten discovery experiments, in order: "paper-1" ... "paper-10".
PAPER_SCENE_NAMES = tuple(PAPER_SCENES)
SCENE_NAMES = (*PAPER_SCENES, "illusion", "random")
#: The procedural suites (procedural.py): ``proc-train-<i>`` (i < 1000), ``proc-val-<i>``, ``proc-test-<i>`` (i < 100).
SUITES = ("proc-train", "proc-val", "proc-test")


def is_scene_name(name: Any) -> bool:
    """Whether ``name`` names a scene: ``paper-1`` ... ``paper-10``, ``illusion``, ``random`` or a suite scene."""
    from selfdisc_gym.procedural import parse_name

    return isinstance(name, str) and (name in SCENE_NAMES or parse_name(name) is not None)


def unknown_scene_message(name: Any) -> str:
    """The error text for a name that ``is_scene_name`` refuses: it lists the known names."""
    return (
        f"unknown scene {name!r}; known scenes: {', '.join(SCENE_NAMES)}, "
        "proc-train-<0..999>, proc-val-<0..99>, proc-test-<0..99>"
    )


def suite_names(split: str) -> list[str]:
    """All scene names of a suite (``"proc-train"``, ``"proc-val"`` or ``"proc-test"``), in index order."""
    from selfdisc_gym.procedural import suite_names as names

    return names(split)


def scene_specs(name: str) -> list[dict[str, Any]]:
    """The object specs (new dicts) of a named scene: ``paper-N``, ``illusion`` or a suite scene.

    ``random`` has none: it is drawn from the env's generator at every reset. An unknown name raises
    ValueError listing the known ones.
    """
    from selfdisc_gym import procedural

    if not isinstance(name, str):
        raise ValueError(f"a scene name must be a string, got {type(name).__name__}")
    if name in PAPER_SCENES or name == "illusion":
        return copy.deepcopy(PAPER_SCENES.get(name, ILLUSION_SCENE))
    if name == "random":
        raise ValueError("scene 'random' has no fixed specs: it is drawn from the env's generator at each reset")
    if procedural.parse_name(name) is None:
        raise ValueError(unknown_scene_message(name))
    return procedural.scene_specs(name)


def random_scene(rng: np.random.Generator) -> list[dict[str, Any]]:
    """One to five objects of random shape, colour, size and kind at non-overlapping spots."""
    n = int(rng.integers(1, 6))
    specs: list[dict[str, Any]] = []
    spots: list[tuple[float, float, float]] = []
    for i in range(n):
        shape = str(rng.choice(["box", "cylinder", "sphere", "truck"], p=[0.4, 0.3, 0.2, 0.1]))
        kind = str(rng.choice(KINDS, p=[0.65, 0.2, 0.15]))
        if shape == "box":
            size = tuple(rng.uniform([0.02, 0.02, 0.02], [0.045, 0.045, 0.06]))
        elif shape == "cylinder":
            size = (rng.uniform(0.02, 0.04), rng.uniform(0.04, 0.12))
        elif shape == "sphere":
            size = (rng.uniform(0.025, 0.04),)
        else:
            size = (0.065, 0.035, 0.04)
        radius = float(np.hypot(size[0], size[1] if shape in ("box", "truck") else size[0]))
        for _ in range(50):
            xy = (float(rng.uniform(*OBJECT_AREA[0])), float(rng.uniform(*OBJECT_AREA[1])))
            if all(math.hypot(xy[0] - x, xy[1] - y) > radius + r + 0.01 for x, y, r in spots):
                break
        else:
            continue
        spots.append((xy[0], xy[1], radius))
        rgba = (*rng.uniform(0.05, 1.0, size=3), 1.0)
        specs.append(
            _obj(f"random {kind} {shape} {i}", shape, size, rgba, xy, kind, yaw=float(rng.uniform(-np.pi, np.pi)))
        )
    return specs


def resolve_scene(scene: Any, rng: np.random.Generator) -> list[ObjectSpec]:
    """Turn a scene name or a list of specs into validated specs; an unknown name lists the known ones."""
    if isinstance(scene, str):
        if scene in PAPER_SCENES:
            return validate_scene(PAPER_SCENES[scene])
        if scene == "illusion":
            return validate_scene(ILLUSION_SCENE)
        if scene == "random":
            return validate_scene(random_scene(rng))
        return validate_scene(scene_specs(scene))  # a suite scene, or ValueError listing the known names
    return validate_scene(scene)


def table_to_world(xy: tuple[float, float]) -> tuple[float, float]:
    """Table-frame (x, y) to world (x, y), metres."""
    return TABLE_CENTER[0] + xy[0], TABLE_CENTER[1] + xy[1]


def object_area_world() -> tuple[tuple[float, float], tuple[float, float]]:
    """World ((x0, x1), (y0, y1)) ranges of the objects' area (``OBJECT_AREA`` moved by the table's centre)."""
    (x0, x1), (y0, y1) = OBJECT_AREA
    (wx0, wy0), (wx1, wy1) = table_to_world((x0, y0)), table_to_world((x1, y1))
    return (wx0, wx1), (wy0, wy1)
