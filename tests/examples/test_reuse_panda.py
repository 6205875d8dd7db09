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


@pytest.fixture(scope="module")
def episode(example: ModuleType) -> Any:
    # seed 2, panda-gym's target marker beside the cube (the example's docstring has all three seeds)
    return example.run(2, **example.SHORT)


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


def test_the_cube_and_the_table_are_not_self_in_the_visual_field(example: ModuleType, episode: Any) -> None:
    level = "pixel_self_visual"
    assert episode.mean_p(level, example.CUBE) <= 0.3
    assert episode.mean_p(level, example.TABLE) <= 0.3


def test_the_self_maps_overlap_the_moving_panda(episode: Any) -> None:
    # the measured levels with a margin (the example's docstring): 0.52 at the top-down level, 0.23 in the
    # visual field, which sees the arm against the floor (against the sky of a lower view it read 0.05)
    assert episode.iou("pixel_self") > 0.45
    assert episode.iou("pixel_self_visual") > 0.15
