"""Scene files: the two formats, known names, and errors that name the file, the scene and the object."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.scene_files import MAX_FILE_BYTES, load_scene_file
from selfdisc_gym.scenes import scene_specs, validate_scene

RED = {"shape": "box", "size": [0.03, 0.03, 0.04], "rgba": [0.9, 0.1, 0.1, 1], "xy": [0.0, 0.05], "kind": "movable"}
POST = {"shape": "cylinder", "size": [0.03, 0.1], "rgba": [0.4, 0.4, 0.4, 1], "xy": [0.08, -0.1], "kind": "fixed"}


def _write(tmp_path: Path, name: str, content: object) -> Path:
    path = tmp_path / name
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


def test_a_list_is_one_scene_named_after_the_file(tmp_path: Path) -> None:
    path = _write(tmp_path, "two_boxes.json", [{**RED, "name": "red box"}, POST])
    scenes = load_scene_file(path)
    assert list(scenes) == ["two_boxes"]
    specs = scenes["two_boxes"]
    assert [s["name"] for s in specs] == ["red box", "fixed cylinder 1"]  # defaults filled in
    assert specs[0]["mass"] == pytest.approx(0.15) and "mass" not in specs[1]
    assert validate_scene(specs) == validate_scene([{**RED, "name": "red box"}, POST])
    assert json.loads(json.dumps(scenes)) == scenes  # ready for run records
    assert load_scene_file(str(path)) == scenes


def test_a_dict_maps_names_to_specs_or_known_scenes(tmp_path: Path) -> None:
    content = {"two-boxes": [RED, {**RED, "xy": [0.0, -0.05]}], "paper-3": "paper-3", "mine": "proc-val-7"}
    scenes = load_scene_file(_write(tmp_path, "my_scenes.json", content))
    assert list(scenes) == ["two-boxes", "paper-3", "mine"]
    assert scenes["paper-3"] == scene_specs("paper-3") and scenes["mine"] == scene_specs("proc-val-7")
    env = SelfDiscoverEnv(scene=scenes["two-boxes"])
    try:
        _, info = env.reset(seed=0)
        assert len(info["objects"]) == 2
    finally:
        env.close()


@pytest.mark.parametrize(
    "content, expected",
    [
        ({"two-boxes": [RED, {**RED, "size": [0.03, "x", 0.03]}]},
         "my_scenes.json: scene 'two-boxes': object 1: 'size' must be 3 finite numbers, got [0.03, 'x', 0.03]"),
        ({"a": [{**RED, "shape": ["box"]}]}, "scene 'a': object 0: 'shape' must be one of"),
        ({"a": [RED, {**RED, "xy": [0.01, 0.05], "name": "twin"}]}, "scene 'a': objects 0 ('movable box 0') and 1 ('twin') overlap"),
        ({"a": [{**POST, "mass": 1.0}]}, "scene 'a': object 0: 'mass' is for movable objects only"),
        ({"a": []}, "scene 'a': must hold 1 to 20 objects, got 0"),
        ({"a": [RED] * 21}, "scene 'a': must hold 1 to 20 objects, got 21"),
        ({"a": {"shape": "box"}}, "scene 'a': must be a list of object specs or a known scene name, got dict"),
        ({"a": "random"}, "scene 'a': 'random' has no fixed objects"),
        ({"a": "kitchen"}, "scene 'a': 'kitchen' is not a known scene name"),
        ({"paper-1": [RED]}, "scene 'paper-1': this is the name of a built-in scene"),
        ({"proc-val-2": "paper-3"}, "a built-in scene's name may only stand for itself"),
        ({"../etc": [RED]}, "scene name '../etc' must be 1 to 64 letters"),
        ({"": [RED]}, "scene name '' must be"),
        ({}, "my_scenes.json: holds no scenes"),
        (5, "my_scenes.json: must hold a list of object specs or an object of scene names"),
        ('{"a": [1], "a": [2]}', "not valid JSON: duplicate key 'a'"),
        ('{"a": [{"shape": "box", "size": [NaN, 1, 1]}]}', "not valid JSON: NaN is not a number JSON allows"),
        ('{"a": [', "my_scenes.json: not valid JSON: Expecting value at line 1"),
        ("[" * 100_000 + "]" * 100_000, "nested 100000 levels deep, at most 64 allowed"),
    ],
)  # fmt: skip
def test_errors_name_the_file_the_scene_and_the_object(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, content: object, expected: str
) -> None:
    _write(tmp_path, "my_scenes.json", content)
    monkeypatch.chdir(tmp_path)  # the message names the path as given
    with pytest.raises(ValueError) as err:
        load_scene_file("my_scenes.json")
    assert expected in str(err.value), str(err.value)


def test_file_level_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="nope.json: no such file"):
        load_scene_file(tmp_path / "nope.json")
    with pytest.raises(ValueError, match="not a regular file"):
        load_scene_file(tmp_path)
    big = tmp_path / "big.json"
    big.write_text("[" + " " * MAX_FILE_BYTES + "]")
    with pytest.raises(ValueError, match="at most 1000000 bytes"):
        load_scene_file(big)
    binary = tmp_path / "bin.json"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match="bin.json: not UTF-8 text"):
        load_scene_file(binary)
    with pytest.raises(ValueError, match="must be a string or a path"):
        load_scene_file(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="scene name 'bad name!' must be"):
        load_scene_file(_write(tmp_path, "bad name!.json", [RED]))
    with pytest.raises(ValueError, match="this is the name of a built-in scene"):
        load_scene_file(_write(tmp_path, "paper-2.json", [RED]))
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="not a regular file"):  # never opened, so nothing blocks
        load_scene_file(fifo)
