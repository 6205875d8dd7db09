"""Object-spec and scene validation (scenes.py): every field's type and range, mass, overlaps, named scenes."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.scenes import (
    ILLUSION_SCENE,
    PAPER_SCENES,
    ObjectSpec,
    random_scene,
    resolve_scene,
    scene_specs,
    validate_scene,
    validate_spec,
)

GOOD = {"shape": "box", "size": [0.03, 0.03, 0.03], "rgba": [1, 0, 0, 1], "xy": [0.0, 0.0], "kind": "movable"}
SNAPSHOT = Path(__file__).parent / "data" / "named_scenes.json"

BAD_VALUES = [
    ("shape", "cone"), ("shape", ["box"]), ("shape", {"box": 1}), ("shape", 3), ("shape", None),
    ("kind", "heavy"), ("kind", ["movable"]), ("kind", True),
    ("size", [0.03, 0.03]), ("size", [0.03, -0.01, 0.03]), ("size", [0.03, 0.2, 0.03]), ("size", "abc"),
    ("size", [True, 0.03, 0.03]), ("size", ["0.03", 0.03, 0.03]), ("size", {"x": 0.03}), ("size", None),
    ("size", [[0.03, 0.03, 0.03]]), ("size", np.full((1, 3), 0.03)), ("size", [0.03, float("inf"), 0.03]),
    ("rgba", [1.0, 0.0, 0.0]), ("rgba", [1.5, 0.0, 0.0, 1.0]), ("rgba", "red"), ("rgba", [1, 0, 0, None]),
    ("xy", [2.0, 0.0]), ("xy", "centre"), ("xy", [0.0]), ("xy", [0.0, float("nan")]), ("xy", 0.0),
    ("mass", -1.0), ("mass", 0.0), ("mass", 5e-324), ("mass", 6.0), ("mass", "0.1"), ("mass", True), ("mass", [0.1]), ("mass", float("nan")),
    ("yaw", float("nan")), ("yaw", "0.3"), ("yaw", [0.3]), ("yaw", 1e9), ("yaw", None),
    ("name", 5), ("name", ""), ("name", "x" * 81), ("name", "a\nb"), ("name", ["a"]),
]  # fmt: skip


@pytest.mark.parametrize("field, value", BAD_VALUES)
def test_every_wrong_field_raises_value_error_naming_it(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=f"object 0: {field!r}"):
        validate_scene([{**GOOD, field: value}])


def test_unknown_missing_and_non_dict_specs_raise() -> None:
    with pytest.raises(ValueError, match="unknown field.*'colour'"):
        validate_spec({**GOOD, "colour": "red"})
    with pytest.raises(ValueError, match="field names must be strings"):
        validate_spec({**GOOD, 3: "x"})
    spec = dict(GOOD)
    del spec["xy"]
    with pytest.raises(ValueError, match="object 2: missing field 'xy'"):
        validate_spec(spec, 2)
    with pytest.raises(ValueError, match="object 0: an object spec must be a dict, got str"):
        validate_scene(["box"])
    with pytest.raises(ValueError, match="a scene must be a scene name or a list of object specs, got str"):
        validate_scene("box")


def test_the_env_refuses_a_bad_spec_before_building(tmp_path: Path) -> None:
    env = SelfDiscoverEnv()
    try:
        with pytest.raises(ValueError, match="'shape' must be one of"):
            env.reset(options={"scene": [{**GOOD, "shape": ["box"]}]})
        with pytest.raises(ValueError, match="'shape' must be one of"):
            SelfDiscoverEnv(scene=[{**GOOD, "shape": ["box"]}])
        _, info = env.reset(seed=0, options={"scene": [GOOD]})  # the env still works afterwards
        assert len(info["objects"]) == 1
    finally:
        env.close()


@pytest.mark.parametrize("kind", ["fixed", "sticker"])
def test_mass_on_a_fixed_object_or_a_sticker_is_an_error(kind: str) -> None:
    assert validate_spec({**GOOD, "kind": kind}).kind == kind
    with pytest.raises(ValueError, match=f"'mass' is for movable objects only; a {kind} object has none"):
        validate_spec({**GOOD, "kind": kind, "mass": 0.2})
    assert validate_spec({**GOOD, "mass": 0.2}).mass == 0.2


def test_numbers_may_be_ints_numpy_scalars_and_arrays() -> None:
    spec = validate_spec(
        {**GOOD, "size": np.array([0.03, 0.03, 0.03]), "xy": (np.float32(0.01), 0), "yaw": np.int64(1)}
    )
    assert spec.size == (0.03, 0.03, 0.03) and spec.xy == (pytest.approx(0.01), 0.0) and spec.yaw == 1.0


def test_an_object_spec_round_trips_through_its_dict() -> None:
    for specs in [*PAPER_SCENES.values(), ILLUSION_SCENE]:
        for spec in validate_scene(specs):
            assert validate_spec(spec.to_dict()) == spec
            assert validate_spec(spec) == spec


# ---------------------------------------------------------------- overlaps
def _at(xy: tuple[float, float], name: str, **extra: object) -> dict:
    return {**GOOD, "xy": list(xy), "name": name, **extra}


def test_overlapping_objects_are_refused_naming_both() -> None:
    with pytest.raises(ValueError, match=r"objects 0 \('a'\) and 1 \('b'\) overlap by 60.0 mm"):
        validate_scene([_at((0, 0), "a"), _at((0, 0), "b")])
    with pytest.raises(ValueError, match=r"objects 1 \('b'\) and 2 \('c'\) overlap by 3.0 mm"):
        validate_scene([_at((0.1, 0.1), "a"), _at((0, 0), "b"), _at((0.0, 0.057), "c")])
    with pytest.raises(ValueError, match="overlap"):
        validate_scene([_at((0, 0), f"box {i}") for i in range(20)])
    cylinder = {"shape": "cylinder", "size": [0.03, 0.05], "kind": "fixed"}
    with pytest.raises(ValueError, match=r"objects 0 \('a'\) and 1 \('post'\) overlap"):
        validate_scene([_at((0, 0), "a"), _at((0.055, 0), "post", **cylinder)])
    sticker = _at((0.0, 0.04), "print", kind="sticker")
    with pytest.raises(ValueError, match=r"\('a'\) and 1 \('print'\) overlap"):
        validate_scene([_at((0, 0), "a"), sticker])


def test_touching_and_nearly_touching_objects_are_accepted() -> None:
    assert len(validate_scene([_at((0, 0), "a"), _at((0.0, 0.06), "b")])) == 2  # faces touch
    assert len(validate_scene([_at((0, 0), "a"), _at((0.0, 0.059), "b")])) == 2  # 1 mm: within the tolerance
    # a box turned 45 degrees beside another: their bounding circles overlap, their footprints do not
    d = 0.03 + 0.03 * math.sqrt(2) + 0.001
    assert len(validate_scene([_at((0, 0), "a"), _at((d, 0), "b", yaw=math.pi / 4)])) == 2
    with pytest.raises(ValueError, match="overlap"):
        validate_scene([_at((0, 0), "a"), _at((d - 0.006, 0), "b", yaw=math.pi / 4)])
    cylinder = {"shape": "cylinder", "size": [0.03, 0.05], "kind": "fixed"}
    assert len(validate_scene([_at((0, 0), "a"), _at((0.0605, 0), "post", **cylinder)])) == 2


# ---------------------------------------------------------------- the named scenes
def test_named_scenes_are_unchanged_and_valid() -> None:
    snapshot = json.loads(SNAPSHOT.read_text())
    raw = {**PAPER_SCENES, "illusion": ILLUSION_SCENE}
    assert json.loads(json.dumps(raw)) == snapshot["raw"]
    validated = {k: [dataclasses.asdict(s) for s in validate_scene(v)] for k, v in raw.items()}
    assert json.loads(json.dumps(validated)) == snapshot["validated"]
    for name, specs in raw.items():
        assert scene_specs(name) == specs and scene_specs(name) is not specs
        assert resolve_scene(name, np.random.default_rng(0)) == validate_scene(specs)


def test_random_scenes_stay_valid() -> None:
    for seed in range(300):
        specs = random_scene(np.random.default_rng(seed))
        assert len(validate_scene(specs)) == len(specs)


def test_random_has_no_fixed_specs_and_unknown_names_are_listed() -> None:
    with pytest.raises(ValueError, match="'random' has no fixed specs"):
        scene_specs("random")
    with pytest.raises(ValueError, match="unknown scene 'kitchen'.*paper-10.*illusion.*proc-test-<0..99>"):
        scene_specs("kitchen")
    with pytest.raises(ValueError, match="a scene name must be a string, got list"):
        scene_specs(["paper-1"])  # type: ignore[arg-type]
    assert isinstance(validate_scene(scene_specs("proc-val-0"))[0], ObjectSpec)
