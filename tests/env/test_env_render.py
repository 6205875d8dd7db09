"""Render modes and frame rate: what an instance advertises can run here; render_fps follows control_hz."""

from __future__ import annotations

import warnings
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import selfdisc_gym  # noqa: F401  (registers the env)
from selfdisc_gym.env import SelfDiscoverEnv


@pytest.fixture
def headless(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)


@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_gymnasium_check_env_with_render_checks_passes_headless(headless: None, render_mode: str | None) -> None:
    env = gym.make("SelfDiscover-v0", render_mode=render_mode)
    try:
        assert env.unwrapped.spec is not None  # so check_env rebuilds the env in every advertised mode
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)  # render and close checks included
        assert [str(w.message) for w in caught] == []
    finally:
        env.close()


def test_headless_instance_advertises_only_rgb_array(headless: None) -> None:
    e = SelfDiscoverEnv()
    try:
        assert e.metadata["render_modes"] == ["rgb_array"]
        assert SelfDiscoverEnv.metadata["render_modes"] == ["rgb_array", "human"]
    finally:
        e.close()
    with pytest.raises(ValueError, match="needs a display"):
        SelfDiscoverEnv(render_mode="human")


def test_instance_with_a_display_advertises_human(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("DISPLAY", ":99")
    e = SelfDiscoverEnv()  # render_mode None: no window is opened
    try:
        assert e.metadata["render_modes"] == ["rgb_array", "human"]
    finally:
        e.close()


@pytest.mark.parametrize("control_hz", [15.0, 30.0, 60.0])
def test_render_fps_follows_control_hz_and_leaves_the_class_alone(headless: None, control_hz: float) -> None:
    env = gym.make("SelfDiscover-v0", render_mode="rgb_array", control_hz=control_hz)
    other = SelfDiscoverEnv(control_hz=20.0)
    try:
        assert env.metadata["render_fps"] == control_hz  # seen through the wrappers too
        assert env.unwrapped.metadata["render_fps"] == control_hz
        assert other.metadata["render_fps"] == 20.0
        assert SelfDiscoverEnv.metadata["render_fps"] == 30
        env.reset(seed=0)
        frame: Any = env.render()  # checked below
        assert isinstance(frame, np.ndarray) and frame.shape == (120, 160, 3)
    finally:
        env.close()
        other.close()
