"""Procedural suites: names, purity, the distributions, and the layout checks against the real env."""

from __future__ import annotations

import hashlib
import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Iterator

import numpy as np
import pytest

from selfdisc_gym import procedural, scene_checks
from selfdisc_gym.camera import Camera, CameraConfig
from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.objects import FLOOR_RGBA, TABLE_RGBA
from selfdisc_gym.robot import JOINT_LOWER, JOINT_UPPER, hand_down_ik, hand_tip_fk, urdf_path
from selfdisc_gym.scene_geometry import footprint, footprint_gap, project, view_projection
from selfdisc_gym.scenes import OBJECT_AREA, SCENE_NAMES, is_scene_name, scene_specs, suite_names, validate_scene

VAL = suite_names("proc-val")


@pytest.fixture(scope="module")
def quiet() -> Iterator[SelfDiscoverEnv]:
    e = SelfDiscoverEnv(image_noise=0.0, light_variation=0.0)
    yield e
    e.close()


# ---------------------------------------------------------------- names
def test_suites_have_their_sizes_and_canonical_names() -> None:
    sizes = {s: len(suite_names(s)) for s in ("proc-train", "proc-val", "proc-test")}
    assert sizes == {"proc-train": 1000, "proc-val": 100, "proc-test": 100}
    assert suite_names("proc-test")[:2] == ["proc-test-0", "proc-test-1"] and VAL[-1] == "proc-val-99"
    with pytest.raises(ValueError, match="proc-train"):
        suite_names("proc-dev")
    with pytest.raises(ValueError, match="suite"):
        suite_names(["proc-val"])  # type: ignore[arg-type]


@pytest.mark.parametrize("name", [*SCENE_NAMES, "proc-train-0", "proc-train-999", "proc-val-99", "proc-test-42"])
def test_known_names_are_scene_names(name: str) -> None:
    assert is_scene_name(name)


@pytest.mark.parametrize(
    "name", ["paper-11", "proc-val-100", "proc-train-1000", "proc-val-01", "proc-test--1", "proc-test-", "proc-val-3 ",
             "PROC-VAL-3", "proc-dev-1", "", 3, None, ["paper-1"]],
)  # fmt: skip
def test_other_names_are_not_scene_names(name: object) -> None:
    assert not is_scene_name(name)


def test_split_seeds_are_disjoint_ranges() -> None:
    seeds = {s: {procedural.scene_seed(n) for n in suite_names(s)} for s in ("proc-train", "proc-val", "proc-test")}
    assert sum(len(v) for v in seeds.values()) == 1200
    assert len(set().union(*seeds.values())) == 1200
    assert max(seeds["proc-train"]) < min(seeds["proc-val"]) and max(seeds["proc-val"]) < min(seeds["proc-test"])


# ---------------------------------------------------------------- purity
def test_a_name_gives_the_same_specs_every_call_and_copies() -> None:
    first = scene_specs("proc-val-5")
    first[0]["xy"][0] = 99.0
    first.append({"shape": "box"})
    again = scene_specs("proc-val-5")
    assert again == procedural.generate(procedural.scene_seed("proc-val-5"))
    assert again[0]["xy"][0] != 99.0 and len(again) == len(first) - 1


def test_a_name_gives_the_same_specs_in_a_fresh_process() -> None:
    code = "import json; from selfdisc_gym.scenes import scene_specs; print(json.dumps(scene_specs('proc-train-17')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={"PYTHONHASHSEED": "12345", "PATH": ""})  # fmt: skip
    assert json.loads(out.stdout) == scene_specs("proc-train-17")


def test_layouts_are_pinned() -> None:
    """A change of the generator changes every suite: this digest must then be updated on purpose."""
    blob = json.dumps([scene_specs(n) for n in VAL[:10]], sort_keys=True).encode()
    assert hashlib.sha256(blob).hexdigest()[:16] == PINNED_DIGEST


PINNED_DIGEST = "cd643a15f219e56b"


def test_reset_seed_varies_noise_not_the_layout(quiet: SelfDiscoverEnv) -> None:
    env = SelfDiscoverEnv(scene="proc-val-3")  # the constructor takes a suite name
    try:
        _, a = env.reset(seed=0)
        _, b = env.reset(seed=1)
        obs_c, c = env.reset(seed=0, options={"scene": "proc-val-4"})
    finally:
        env.close()
    assert [o["name"] for o in a["objects"]] == [s["name"] for s in scene_specs("proc-val-3")]
    assert np.allclose([o["xyz"] for o in a["objects"]], [o["xyz"] for o in b["objects"]], atol=1e-9)
    assert [o["name"] for o in c["objects"]] == [s["name"] for s in scene_specs("proc-val-4")]
    with pytest.raises(ValueError, match="proc-val-<0..99>"):
        SelfDiscoverEnv(scene="proc-val-100")


# ---------------------------------------------------------------- the distributions
def test_val_suite_spans_every_kind_shape_and_look_alike_colour() -> None:
    counts: Counter[str] = Counter()
    for name in VAL:
        specs = scene_specs(name)
        validate_scene(specs)
        assert 2 <= len(specs) <= 5 and any(s["kind"] == "movable" for s in specs), name
        assert len({s["name"] for s in specs}) == len(specs), name
        for s in specs:
            assert (
                OBJECT_AREA[0][0] <= s["xy"][0] <= OBJECT_AREA[0][1]
                and OBJECT_AREA[1][0] <= s["xy"][1] <= OBJECT_AREA[1][1]
            )
            assert ("mass" in s) == (s["kind"] == "movable")
            chain = "(chain" in s["name"]
            counts[f"{s['kind']} {s['shape']}{' chain' if chain else ''}"] += 1
            counts[s["name"].split(" ")[0]] += 1
    for key in ["movable box", "movable cylinder", "movable sphere", "movable truck", "fixed box", "fixed cylinder",
                "sticker box", "sticker cylinder", "movable box chain", "movable cylinder chain"]:  # fmt: skip
        assert counts[key] >= 2, (key, counts)
    for colour in ("tan", "charcoal", "silver", "slate", "steel"):
        assert counts[colour] >= 2, (colour, counts)
    span = np.array([s["xy"] for n in VAL for s in scene_specs(n)])
    assert np.ptp(span[:, 0]) > 0.2 and np.ptp(span[:, 1]) > 0.3  # over the whole area, not one spot


def test_look_alike_colours_are_those_of_the_stage_and_the_robot() -> None:
    materials = {m.get("name"): [float(v) for v in m.find("color").get("rgba").split()][:3]  # type: ignore[union-attr]
                 for m in ET.parse(urdf_path()).getroot().iter("material") if m.find("color") is not None}  # fmt: skip
    want = {"tan": TABLE_RGBA[:3], "charcoal": FLOOR_RGBA[:3], "silver": materials["arm"],
            "steel blue": materials["hand"], "slate": materials["torso"]}  # fmt: skip
    assert {k: tuple(v) for k, v in procedural.LOOKALIKES.items()} == {k: tuple(v) for k, v in want.items()}
    for name in VAL:
        for s in scene_specs(name):
            colour = next((c for c in procedural.LOOKALIKES if s["name"].startswith(c + " ")), None)
            if colour is not None:
                assert np.max(np.abs(np.array(s["rgba"][:3]) - procedural.LOOKALIKES[colour])) <= 0.03 + 1e-9
                assert not (colour == "tan" and s["kind"] == "sticker")


def test_chains_touch_and_other_objects_keep_the_gap() -> None:
    touching = 0
    for name in VAL:
        specs = validate_scene(scene_specs(name))
        for i, a in enumerate(specs):
            for b in specs[i + 1 :]:
                gap = footprint_gap(footprint(a.shape, a.size, a.xy, a.yaw), footprint(b.shape, b.size, b.xy, b.yaw))
                ca, cb = scene_checks.chain_of(a.name), scene_checks.chain_of(b.name)
                if ca is not None and ca == cb and math.dist(a.xy, b.xy) < 0.075:  # neighbours in one chain
                    assert -0.002 <= gap <= 0.002, (name, a.name, b.name, gap)
                    touching += 1
                elif ca is None or ca != cb:
                    assert gap >= scene_checks.GAP - 1e-9 if a.kind != "sticker" and b.kind != "sticker" else gap >= 0.0
    assert touching >= 10


def test_every_object_has_a_push_start_the_hand_reaches() -> None:
    for name in VAL:
        for spec in validate_scene(scene_specs(name)):
            ok = []
            for p in scene_checks.push_starts(spec):
                q = hand_down_ik(*p)
                ok.append(np.linalg.norm(hand_tip_fk(q) - p) < 0.005 and np.all((q > JOINT_LOWER) & (q < JOINT_UPPER)))
            assert any(ok), (name, spec.name)


# ---------------------------------------------------------------- checks against pybullet
def test_numpy_camera_agrees_with_the_env_camera(quiet: SelfDiscoverEnv) -> None:
    pts = np.array([[0.53, 0.10, 0.70], [0.40, -0.07, 0.70], [0.66, 0.31, 0.82], [0.38, 0.34, 0.90], [1.2, -0.5, 0.1]])
    for config in (CameraConfig(), CameraConfig(width=200, height=100, fov_deg=50.0, eye=(0.1, 0.05, 1.3))):
        cam = Camera(quiet.world.client, config)
        assert np.allclose(project(pts, config), cam.project(pts), atol=1e-6)
        assert np.allclose(view_projection(config), cam._mvp, atol=1e-9)


def test_objects_are_seen_by_the_env_camera_and_not_hidden(quiet: SelfDiscoverEnv) -> None:
    """Every object of 20 val and 10 train scenes shows >= 60 % of the pixels it has alone in the scene."""
    for name in VAL[:20] + suite_names("proc-train")[:10]:
        specs = scene_specs(name)
        _, info = quiet.reset(seed=0, options={"scene": name})
        shown = np.bincount(info["seg"].ravel(), minlength=2 + len(specs))
        for k, spec in enumerate(specs):
            _, alone = quiet.reset(seed=0, options={"scene": [spec]})
            full = int((alone["seg"] == 2).sum())
            assert full >= 30, (name, spec["name"], full)  # inside the image, not behind the arm
            assert shown[2 + k] >= 0.6 * full, (name, spec["name"], int(shown[2 + k]), full)


def test_layout_checks_catch_hidden_unreachable_and_outside_objects() -> None:
    ball = {"shape": "sphere", "size": [0.03], "rgba": [1, 0, 0, 1], "kind": "movable", "name": "ball"}
    post = {"shape": "cylinder", "size": [0.035, 0.12], "rgba": [0.5, 0.5, 0.5, 1], "kind": "fixed", "name": "post"}
    assert scene_checks.layout_problems([{**ball, "xy": [0.0, 0.0]}]) == []
    # a small sticker just behind a tall post, seen from the eye, is hidden
    hidden = scene_checks.layout_problems([{**post, "xy": [-0.07, 0.0]}, {**ball, "kind": "sticker", "size": [0.015], "xy": [0.0, -0.01]},
                                           {**ball, "xy": [0.0, 0.15], "name": "b2"}])  # fmt: skip
    assert any("hidden" in p and "'ball'" in p for p in hidden), hidden
    far = scene_checks.layout_problems([{**ball, "xy": [0.30, -0.45]}])
    assert any("push start" in p for p in far) or any("image" in p for p in far), far
    assert any("image" in p for p in scene_checks.layout_problems([{**ball, "xy": [-0.3, 0.45]}]))
    near = scene_checks.layout_problems([{**ball, "xy": [0.0, 0.0]}, {**post, "xy": [0.0, 0.07]}])
    assert any("apart" in p for p in near), near
    assert scene_checks.layout_problems([{**post, "xy": [0.0, 0.0]}]) == ["no movable object"]
