"""The scene vocabulary: the table, object specs and their validation (no named scene, no suite).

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

This module is the base of the scene modules: ``objects.py`` (building the bodies), ``scene_checks.py``
(layout checks), ``procedural.py`` (the suites) and ``scenes.py`` (the catalogue of named scenes, which
re-exports every name here) import it, and it imports none of them.
"""

from __future__ import annotations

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
#: Colours of the stage (objects.py builds it): the floor and the table's top.
FLOOR_RGBA = (0.32, 0.33, 0.36, 1.0)  # grey floor
TABLE_RGBA = (0.62, 0.52, 0.40, 1.0)  # wooden table top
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


def table_to_world(xy: tuple[float, float]) -> tuple[float, float]:
    """Table-frame (x, y) to world (x, y), metres."""
    return TABLE_CENTER[0] + xy[0], TABLE_CENTER[1] + xy[1]


def object_area_world() -> tuple[tuple[float, float], tuple[float, float]]:
    """World ((x0, x1), (y0, y1)) ranges of the objects' area (``OBJECT_AREA`` moved by the table's centre)."""
    (x0, x1), (y0, y1) = OBJECT_AREA
    (wx0, wy0), (wx1, wy1) = table_to_world((x0, y0)), table_to_world((x1, y1))
    return (wx0, wx1), (wy0, wy1)
