"""Scenes: the catalogue of named scenes and the procedural suites, by name.

The vocabulary (the table, object specs and their validation: what an object spec holds, its ranges
and why) is ``specs.py``; its public names are importable from here too.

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
tuned or trained on ``proc-test``. The cluttered suites ``proc-clutter-train-<i>`` (0..999),
``proc-clutter-val-<i>`` and ``proc-clutter-test-<i>`` (0..99) hold 7 to 10 objects each, a third to a
half of them distractors (fixed posts and blocks, stickers, table-tone prints), and one or two chains,
under the same checks; their episodes last 1,800 steps by default (``procedural.EPISODE_STEPS``).
Nothing is tuned or trained on ``proc-clutter-test`` either.

Names: :func:`is_scene_name` (any of the above), :func:`scene_specs` (the specs of a named scene),
:func:`suite_names` (all names of a suite). Scenes from JSON files: ``scene_files.load_scene_file``.
"""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np

from selfdisc_gym import procedural

# The vocabulary, re-exported (these names were defined here before specs.py held them).
from selfdisc_gym.specs import (  # noqa: F401
    DEFAULT_MASS,
    KINDS,
    OBJECT_AREA,
    OVERLAP_TOLERANCE,
    SHAPES,
    TABLE_CENTER,
    TABLE_HALF,
    TABLE_TOP,
    ObjectSpec,
    check_overlaps,
    object_area_world,
    spec_footprint,
    table_to_world,
    validate_scene,
    validate_spec,
)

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
#: The procedural suites (procedural.py): ``proc-train-<i>`` (i < 1000), ``proc-val-<i>``, ``proc-test-<i>`` (i < 100),
#: and the cluttered ones, ``proc-clutter-train-<i>`` (i < 1000), ``proc-clutter-val-<i>``, ``proc-clutter-test-<i>``.
SUITES = ("proc-train", "proc-val", "proc-test", "proc-clutter-train", "proc-clutter-val", "proc-clutter-test")


def is_scene_name(name: Any) -> bool:
    """Whether ``name`` names a scene: ``paper-1`` ... ``paper-10``, ``illusion``, ``random`` or a suite scene."""
    return isinstance(name, str) and (name in SCENE_NAMES or procedural.parse_name(name) is not None)


def unknown_scene_message(name: Any) -> str:
    """The error text for a name that ``is_scene_name`` refuses: it lists the known names."""
    return (
        f"unknown scene {name!r}; known scenes: {', '.join(SCENE_NAMES)}, "
        "proc-train-<0..999>, proc-val-<0..99>, proc-test-<0..99>, "
        "proc-clutter-train-<0..999>, proc-clutter-val-<0..99>, proc-clutter-test-<0..99>"
    )


def suite_names(split: str) -> list[str]:
    """All scene names of a suite (one of ``SUITES``: ``"proc-train"``, ``"proc-clutter-val"``, ...), in index order."""
    return procedural.suite_names(split)


def scene_specs(name: str) -> list[dict[str, Any]]:
    """The object specs (new dicts) of a named scene: ``paper-N``, ``illusion`` or a suite scene.

    ``random`` has none: it is drawn from the env's generator at every reset. An unknown name raises
    ValueError listing the known ones.
    """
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
