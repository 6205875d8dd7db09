"""Bad observations at reset / step time (sensors.py): rejected naming the signal, or tolerated as the
wrapper's docstring says."""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.wrappers import SelfPerception

H, W = 120, 160
FULL = {"image": "image", "motion": "joint_vel", "force": "force", "proximity": "proximity", "ee_uv": "ee_uv"}


class Spoiled(gym.Env):
    """A bar 'arm' moved by two joint velocities, with skin and end effector; from step ``at`` on,
    ``spoil`` edits each observation."""

    def __init__(self, spoil: Callable[[dict[str, Any]], None] = lambda o: None, at: int = 3) -> None:
        self.action_space = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "image": gym.spaces.Box(0, 255, (H, W, 3), np.uint8),
                "joint_vel": gym.spaces.Box(-np.inf, np.inf, (2,), np.float32),
                "force": gym.spaces.Box(0.0, np.inf, (8,), np.float32),
                "proximity": gym.spaces.Box(0.0, 1.0, (8,), np.float32),
                "ee_uv": gym.spaces.Box(-1e4, 1e4, (2,), np.float32),
            }
        )
        self.spoil, self.at = spoil, at

    def _obs(self) -> dict[str, Any]:
        img = np.full((H, W, 3), 100, np.uint8)
        img[30:40, : self.x] = (230, 150, 60)
        img[80:100, 110:130] = (40, 180, 70)
        obs = {
            "image": img,
            "joint_vel": np.array([self.v, 0.0], np.float32),
            "force": np.zeros(8, np.float32),
            "proximity": np.zeros(8, np.float32),
            "ee_uv": np.array([self.x, 35.0], np.float32),
        }
        if self.t >= self.at:
            self.spoil(obs)
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.t, self.x, self.v = 0, 60, 0.0
        return self._obs(), {}

    def step(self, action: Any):
        self.t += 1
        self.v = 2.0 * float(action[0])
        self.x = int(np.clip(self.x + round(self.v), 20, 100))
        return self._obs(), 0.0, False, False, {}


def _play(spoil: Callable[[dict[str, Any]], None], at: int = 3, steps: int = 6) -> list[dict[str, Any]]:
    env = SelfPerception(Spoiled(spoil, at), sensors=FULL)
    out = [env.reset(seed=0)[0]]
    for _ in range(steps):
        out.append(env.step(np.array([0.5, 0.2], np.float32))[0])
    return out


def _drop(key: str) -> Callable[[dict[str, Any]], None]:
    return lambda o: o.pop(key)


def _put(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
    return lambda o: o.__setitem__(key, value)


@pytest.mark.parametrize("key", ["image", "joint_vel", "force", "proximity", "ee_uv"])
def test_a_missing_key_at_step_time_is_a_value_error_naming_it(key: str) -> None:
    with pytest.raises(ValueError, match=f"observation has no key '{key}'"):
        _play(_drop(key))


def test_a_missing_key_at_reset_is_a_value_error_too() -> None:
    with pytest.raises(ValueError, match="observation has no key 'force'"):
        _play(_drop("force"), at=0)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("force", np.zeros(7, np.float32), "'force' must give 8 values .* got 7"),
        ("proximity", np.zeros(9, np.float32), "'proximity' must give 8 values .* got 9"),
        ("joint_vel", np.zeros(3, np.float32), "'motion' must give 2 values .* got 3"),
        ("ee_uv", np.zeros(3, np.float32), "'ee_uv' must give 2 numbers"),
        ("image", np.zeros((120, 160, 3), np.float32), "'image' must be an HxWx3 uint8 image"),
        ("image", np.zeros((120, 160), np.uint8), "'image' must be an HxWx3 uint8 image"),
        ("image", np.zeros((60, 80, 3), np.uint8), "'image' changed size"),
        ("force", np.array(["a"] * 8), "'force' must give numbers"),
        ("joint_vel", None, "'motion' must give numbers"),
    ],
)
def test_wrong_lengths_shapes_and_types_are_rejected(key: str, value: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        _play(_put(key, value))


def test_a_failing_sensor_callable_is_named() -> None:
    env = SelfPerception(Spoiled(), sensors={**FULL, "proximity": lambda o: o["sonar"]})
    with pytest.raises(ValueError, match="sensor 'proximity': its callable failed.*sonar"):
        env.reset(seed=0)


def test_non_finite_cells_are_tolerated_with_one_warning_and_change_nothing_else() -> None:
    def nan_cells(o: dict[str, Any]) -> None:
        o["force"] = o["force"].copy()
        o["force"][2] = np.inf
        o["proximity"] = np.full(8, np.nan, np.float32)

    clean = _play(lambda o: None)
    with pytest.warns(RuntimeWarning) as caught:
        spoiled = _play(nan_cells)
    assert sorted(str(w.message).split("'")[1] for w in caught) == ["force", "proximity"]
    for a, b in zip(clean, spoiled, strict=True):
        np.testing.assert_array_equal(a["self_map"], b["self_map"])
        np.testing.assert_array_equal(a["touching"], b["touching"])


def test_a_non_finite_end_effector_means_no_line_prior() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning: an unknown end effector is not a fault
        unknown = _play(_put("ee_uv", np.array([np.nan, np.inf], np.float32)))
    known = _play(lambda o: None)
    assert np.isfinite(unknown[-1]["self_map"]).all()
    # the line prior raises the self map on the line from the bottom-left corner to the end effector
    assert unknown[-1]["self_map"][0, 18, 3] < known[-1]["self_map"][0, 18, 3]


def _with_depth(depth: Callable[[dict[str, Any]], Any]) -> list[dict[str, Any]]:
    from dataclasses import replace

    from selfdisc_gym.wrappers import PerceptionConfig

    cfg = PerceptionConfig()
    cfg = replace(cfg, attention=replace(cfg.attention, elevation=0.01))
    env = SelfPerception(Spoiled(), sensors={**FULL, "depth": depth}, config=cfg)
    out = [env.reset(seed=0)[0]]
    for _ in range(6):
        out.append(env.step(np.array([0.5, 0.2], np.float32))[0])
    return out


def test_a_depth_image_of_another_size_is_rejected_naming_the_image_size() -> None:
    with pytest.raises(ValueError, match=r"'depth' must give the image's \(120, 160\) depths, got shape \(60, 80\)"):
        _with_depth(lambda o: np.ones((60, 80), np.float32))


def test_unknown_depths_stand_nowhere_and_perceive_as_no_depth_at_all() -> None:
    """NaN, infinite and non-positive depths are unknown pixels (a depth camera's holes): no pixel stands,
    and every output equals the run without a depth sensor."""
    holes = _with_depth(lambda o: np.where(np.arange(W) % 2, np.nan, -1.0) * np.ones((H, 1), np.float32))
    none = _play(lambda o: None)
    for a, b in zip(none, holes, strict=True):
        for key in ("self_map", "objects", "touching"):
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
