"""The depth observation (``depth=True``): what stands on the table is nearer than the table's plane, what
is printed on it is not, and asking for depth changes nothing else of an episode."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils.env_checker import check_env

import selfdisc_gym  # noqa: F401  (registers the env)
from selfdisc_gym.env import DEPTH_STEP, SelfDiscoverEnv

SCENE = "proc-train-13"  # two trucks, a cylinder, a tan box (the table's colour) and a disc sticker


def test_depth_is_observed_only_when_asked_and_passes_the_env_checker() -> None:
    plain, deep = SelfDiscoverEnv(scene=SCENE), gym.make("SelfDiscover-v0", scene=SCENE, depth=True)
    try:
        assert isinstance(plain.observation_space, spaces.Dict) and isinstance(deep.observation_space, spaces.Dict)
        assert "depth" not in plain.observation_space.spaces
        space = deep.observation_space["depth"]
        assert space.shape == (120, 160) and space.dtype == np.float32
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(deep.unwrapped)
        assert [str(w.message) for w in caught] == []
    finally:
        plain.close()
        deep.close()


def test_asking_for_depth_leaves_every_other_observation_and_the_truth_equal() -> None:
    envs = [gym.make("SelfDiscover-v0", scene=SCENE, depth=d) for d in (False, True)]
    try:
        obs = [e.reset(seed=3)[0] for e in envs]
        for _ in range(20):
            action = envs[0].action_space.sample()
            steps = [e.step(action) for e in envs]
            obs = [s[0] for s in steps]
            for key in obs[0]:
                np.testing.assert_array_equal(obs[0][key], obs[1][key], err_msg=key)
            np.testing.assert_array_equal(steps[0][4]["seg"], steps[1][4]["seg"])
        assert set(obs[1]) - set(obs[0]) == {"depth"}
    finally:
        for e in envs:
            e.close()


def test_objects_stand_nearer_than_the_table_plane_and_the_sticker_lies_on_it() -> None:
    """The table's pixels (ground truth) have an inverse depth affine in the pixel, as a plane seen by a
    pinhole camera (to the 1 mm steps); each object's pixels are mostly 1 % or more nearer than it, the
    printed disc's are not."""
    env = SelfDiscoverEnv(scene=SCENE, depth=True)
    try:
        obs, info = env.reset(seed=0)
        depth, seg = obs["depth"].astype(np.float64), info["seg"]
        assert np.all(np.abs(depth / DEPTH_STEP - np.round(depth / DEPTH_STEP)) < 1e-3)
        v, u = np.nonzero(seg >= 0)
        inv = 1.0 / depth[v, u]
        design = np.stack([u, v, np.ones_like(u)], axis=1).astype(np.float64)
        near_table = (seg[v, u] == 0) & (depth[v, u] < 1.2)  # the table top (the floor lies beyond 1.2 m here)
        coef = np.linalg.lstsq(design[near_table], inv[near_table], rcond=None)[0]
        plane = (design @ coef).reshape(-1)
        rel = inv / plane - 1.0
        assert np.percentile(np.abs(rel[near_table]), 99) < 0.003
        for o in info["objects"]:
            mine = seg[v, u] == o["label"]
            share = float(np.mean(rel[mine] > 0.01))
            if o["kind"] == "sticker":
                assert share < 0.05, (o["name"], share)
            else:
                assert share > 0.8, (o["name"], share)
    finally:
        env.close()
