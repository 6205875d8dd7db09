"""examples/reuse_panda.py: SelfPerception on panda-gym's PandaPush-v3, one short episode scored against
pybullet's segmentation mask (panda-gym comes with the [test] extra)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest
from selfdisc_gym.wrappers.interaction import InteractionConfig
from selfdisc_gym.wrappers.top_down import chain_distance

pytest.importorskip("panda_gym", reason="the [test] extra")

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("reuse_panda", ROOT / "examples" / "reuse_panda.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up there
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module", params=[0, 2], ids=["seed0", "seed2"])
def episode(example: ModuleType, request: pytest.FixtureRequest) -> Any:
    # seed 0, the cube small and near the robot's base (its segment is 13-16 pixels); seed 2, panda-gym's
    # target marker beside the cube (the example's docstring has all three seeds)
    return example.run(request.param, **example.SHORT)


def test_the_camera_frame_is_panda_gyms_render(example: ModuleType) -> None:
    panda = example.gym.make(
        "PandaPush-v3", render_mode="rgb_array", render_width=160, render_height=120, **example.CAMERA
    )
    camera = example.PandaCamera(panda, example.PandaSignals(panda))
    obs, _ = camera.reset(seed=0)
    assert np.array_equal(obs["pixels"], panda.render())
    # the depth image in metres along the optical axis: on the cube, its centre's depth less at most its 2 cm
    view = np.reshape(camera.signals.view, (4, 4)).T  # pybullet's matrices are column-major
    centre = -(view @ np.append(obs["observation"][6:9], 1.0))[2]  # the camera looks down its -z axis
    assert -0.03 < centre - float(np.median(obs["depth"][camera.truth() == example.CUBE])) < 0.03
    camera.close()


def test_the_end_effector_pixel_lies_on_the_panda_in_the_segmentation_mask(episode: Any) -> None:
    assert len(episode.ee_on_robot) == episode.frames and all(episode.ee_on_robot)


def test_arm_motion_follows_the_scripted_motion(episode: Any) -> None:
    phases, p = np.array(episode.phases), np.array(episode.p_body_moving)
    assert p[phases == "sweep"].mean() > 0.7
    assert p[phases == "rest"][-3:].max() < 0.2  # the arm has rested for half a second


def test_touch_comes_with_the_push_only(episode: Any) -> None:
    phases, p = np.array(episode.phases), np.array(episode.p_touch)
    assert p[phases == "push"].max() > 0.5
    assert p[np.isin(phases, ["sweep", "rest", "settle"])].max() < 0.5


def test_the_pushed_cube_is_discovered_and_nothing_else(example: ModuleType, episode: Any) -> None:
    first_touch = 1 + int(np.argmax(np.array(episode.p_touch) > 0.5))
    assert episode.cube_moved > 0.05
    assert episode.discovered is not None and episode.discovered > first_touch
    assert episode.false == {}


@pytest.mark.parametrize("level", ["pixel_self_visual", "pixel_self"])
def test_the_cube_and_the_table_are_not_self(example: ModuleType, episode: Any, level: str) -> None:
    # the bound at both levels; at the top-down level these short episodes read 0.26 (seed 0) and
    # 0.23 (seed 2) on the cube, 0.36 and 0.34 with the default body prior (``--default-prior``: floor 0.3,
    # 0.9 on the chain)
    assert episode.mean_p(level, example.CUBE) <= 0.3
    assert episode.mean_p(level, example.TABLE) <= 0.3


def test_the_cube_is_attended_before_the_push(episode: Any) -> None:
    # with the default smallest segment (0.0008 of the image, 15 pixels) seed 0's cube is attended in 21 of
    # the 100 frames, with the example's 0.0004 in all of them
    phases, attended = np.array(episode.phases), np.array(episode.cube_attended)
    assert attended[np.isin(phases, ["sweep", "rest"])].mean() > 0.8


def test_the_withdrawn_hand_leaves_the_pushed_cube_clear_of_the_arm_region(example: ModuleType) -> None:
    # the example's whole scripted motion on seed 0 (physics only, no render): at rest after the withdrawal
    # every corner of the cube lies farther from the arm's chain than the interaction check's arm region
    # reaches (its radius, its margin and the ring around a mask), or the cube's place is never read
    # (the withdrawal above x = -0.25 left a corner 20.9 pixels from it, inside the 22.2)
    panda = example.gym.make("PandaPush-v3", max_episode_steps=None, **example.CAMERA)
    signals = example.PandaSignals(panda)
    obs, _ = panda.reset(seed=0)
    cube0 = np.asarray(obs["observation"][6:9], dtype=np.float64)
    path, phases = example.scripted_path(obs["observation"][:3], cube0, signals.image_right(), **example.FULL)
    for target in path:
        obs, *_ = panda.step(example.towards(obs, target))
    assert phases[-1] == "settle"
    lo, hi = (np.array(c) for c in signals.client.getAABB(signals.cube))
    corners = [signals.pixel(np.where([i & 1, i & 2, i & 4], hi, lo)) for i in range(8)]
    uv = np.array(corners)
    reach = InteractionConfig()
    band = reach.arm_radius * example.WIDTH + reach.arm_margin + reach.ring
    assert chain_distance(signals.arm_uv(obs), uv[:, 0], uv[:, 1]).min() > band
    assert np.linalg.norm(obs["observation"][6:8] - cube0[:2]) > 0.05  # it was pushed
    panda.close()


def test_the_self_maps_overlap_the_moving_panda(episode: Any) -> None:
    # the bound at the top-down level (0.55 and 0.56 measured on these short episodes); 0.22 in the
    # visual field, which sees the arm against the floor (against the sky of a lower view it read 0.05)
    assert episode.iou("pixel_self") >= 0.5
    assert episode.iou("pixel_self_visual") > 0.15
