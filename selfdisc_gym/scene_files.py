"""Scenes from JSON files: ``load_scene_file("my_scenes.json")`` -> {scene name: [object spec dicts]}.

A scene file is data, read with ``json`` only (no code, no includes, no other file is opened, the path
is used as given: no ``~`` or variable expansion) by ``selfdisc_gym.files``: a regular file of at most
``MAX_FILE_BYTES`` (1 MB), UTF-8, nested at most 64 levels. It holds either

- a list of object specs: one scene, named after the file's stem (``two_boxes.json`` -> ``"two_boxes"``)::

    [{"shape": "box", "size": [0.03, 0.03, 0.04], "rgba": [0.9, 0.1, 0.1, 1], "xy": [0.0, 0.05],
      "kind": "movable", "name": "red box"},
     {"shape": "cylinder", "size": [0.03, 0.1], "rgba": [0.4, 0.4, 0.4, 1], "xy": [0.08, -0.1],
      "kind": "fixed", "name": "grey post"}]

- or an object of scene names to spec lists, or to the name of a known scene (``paper-3``,
  ``illusion``, ``proc-val-7``; not ``random``, which is drawn anew at every reset)::

    {"two-boxes": [{...}, {...}], "sticker-only": [{...}], "paper-3": "paper-3", "my-val": "proc-val-7"}

Object specs are those of ``specs.py`` (``shape``, ``size``, ``rgba``, ``xy``, ``kind``, optional
``mass``, ``yaw``, ``name``), validated as the env validates them, overlaps included. A scene name is
1 to 64 characters: letters, digits, space, ``_ . + -``, starting with a letter or digit; a built-in
scene's name may only map to that very scene. A scene holds 1 to 20 objects. Duplicate names in one
JSON object, NaN and Infinity are refused.

Every error is a ValueError whose message names the file, the scene and the object, e.g.
``my_scenes.json: scene 'two-boxes': object 1: 'size' must be 3 finite numbers, got [0.03, 'x', 0.03]``.

The returned specs are plain dicts (validated, defaults filled in: ``yaw``, ``name``, ``mass`` of a
movable object) in the file's order, ready for ``SelfDiscoverEnv(scene=specs)`` or
``env.reset(options={"scene": specs})``, and JSON-serialisable for run records.
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import Any

from selfdisc_gym.files import read_json
from selfdisc_gym.scenes import is_scene_name, scene_specs, validate_scene

#: Largest scene file read (bytes).
MAX_FILE_BYTES = 1_000_000
#: Most objects in one scene (as ``scenes.validate_scene``).
MAX_OBJECTS = 20
_SCENE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9 _.+-]{0,63}")


def _check_name(name: Any, label: str) -> str:
    if not isinstance(name, str) or _SCENE_NAME.fullmatch(name) is None:
        raise ValueError(
            f"{label}: scene name {name!r} must be 1 to 64 letters, digits, spaces or '_.+-', starting with a letter or digit"
        )
    return name


def _scene(name: str, value: Any, label: str) -> list[dict[str, Any]]:
    where = f"{label}: scene {name!r}"
    if isinstance(value, str):
        if value == "random":
            raise ValueError(f"{where}: 'random' has no fixed objects (it is drawn at every reset); list the specs")
        if not is_scene_name(value):
            raise ValueError(f"{where}: {value!r} is not a known scene name (paper-1..10, illusion, proc-<split>-<i>)")
        if is_scene_name(name) and name != value:
            raise ValueError(f"{where}: a built-in scene's name may only stand for itself, not for {value!r}")
        return scene_specs(value)
    if is_scene_name(name):
        raise ValueError(f"{where}: this is the name of a built-in scene; give the file's scene another name")
    if not isinstance(value, list):
        raise ValueError(f"{where}: must be a list of object specs or a known scene name, got {type(value).__name__}")
    if not 1 <= len(value) <= MAX_OBJECTS:
        raise ValueError(f"{where}: must hold 1 to {MAX_OBJECTS} objects, got {len(value)}")
    try:
        return [spec.to_dict() for spec in validate_scene(value)]
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


def load_scene_file(path: str | os.PathLike[str]) -> dict[str, list[dict[str, Any]]]:
    """Read a JSON scene file; returns {scene name: validated object spec dicts}, in the file's order.

    ``path``: the file, used as given. A list of specs is one scene named after the file's stem; an
    object maps scene names to spec lists or to known scene names (see the module docstring for the
    format and the limits). Raises ValueError naming the file, the scene, the object and the field.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"a scene file path must be a string or a path, got {type(path).__name__}")
    label = os.fspath(path)
    if isinstance(label, bytes):
        raise ValueError("a scene file path must be text, not bytes")
    data = read_json(label, MAX_FILE_BYTES, label)
    if isinstance(data, list):
        stem = Path(label).stem
        _check_name(stem, f"{label}: (a list of specs is one scene named after the file)")
        return {stem: _scene(stem, data, label)}
    if not isinstance(data, dict):
        raise ValueError(
            f"{label}: must hold a list of object specs or an object of scene names to spec lists, got {type(data).__name__}"
        )
    if not data:
        raise ValueError(f"{label}: holds no scenes")
    return {_check_name(name, label): _scene(name, value, label) for name, value in data.items()}
