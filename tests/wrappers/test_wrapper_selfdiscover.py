"""SelfPerception in the loop on SelfDiscover-v0 with the naive motion (kept short: 250 steps)."""

from __future__ import annotations

import os
import warnings
from typing import Any, cast

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.wrappers import AttentionConfig, PerceptionConfig, SelfPerception
from selfdisc_gym.wrappers.perception import LAYERS

import selfdisc_gym  # noqa: F401

STEPS = 250


@pytest.fixture(scope="module")
def run() -> list[dict]:
    from selfdisc_gym.agents.policies.naive import NaiveMotion

    env = SelfPerception(gym.make("SelfDiscover-v0"))
    policy = NaiveMotion(seed=0, dt=env.get_wrapper_attr("dt"))
    obs, info = env.reset(seed=0, options={"scene": "paper-1"})
    assert env.observation_space.contains(obs)
    out = []
    for _ in range(STEPS):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        out.append(
            {
                "seg": info["seg"],
                "p": info["perception"],
                "moving": info["arm_moving"],
                "objects": info["objects"],
                "reward": reward,
                "intrinsic": info["intrinsic_reward"],
                "ok": env.observation_space.contains(obs),
            }
        )
    env.close()
    return out


def _iou(true: np.ndarray, pred: np.ndarray) -> float:
    return float((true & pred).sum() / max((true | pred).sum(), 1))


def test_self_map_overlaps_the_robot_far_better_than_chance(run) -> None:
    """IoU of P(self) > 0.6 with info["seg"] == 1 over steps 100-250, against the IoU a map with the
    same self share but placed at random would reach. Measured (seed 0, paper-1): 0.45 with
    top-down and 0.38 without, against 0.05 for chance."""
    ious, ious_vis, chance = [], [], []
    for r in run[100:]:
        true = r["seg"] == 1
        pred = r["p"]["pixel_self"] > 0.6
        ious.append(_iou(true, pred))
        ious_vis.append(_iou(true, r["p"]["pixel_self_visual"] > 0.6))
        p, q = true.mean(), pred.mean()
        chance.append(p * q / max(p + q - p * q, 1e-9))
    assert np.mean(ious) > 0.35, np.mean(ious)
    assert np.mean(ious_vis) > 0.3, np.mean(ious_vis)
    assert np.mean(ious) > 2.5 * np.mean(chance), (np.mean(ious), np.mean(chance))


def test_observations_fit_the_space_and_rewards_are_finite(run) -> None:
    assert all(r["ok"] for r in run)
    intr = np.array([r["intrinsic"] for r in run])
    assert np.isfinite(intr).all() and intr.max() > 0.0
    assert all(r["reward"] == pytest.approx(r["intrinsic"]) for r in run)  # env reward is 0


def test_still_fixed_object_is_out_and_not_usable(run) -> None:
    fixed = [o["label"] for o in run[0]["objects"] if o["kind"] == "fixed"]
    assert fixed
    seen = []
    for r in run[100:]:
        for po in r["p"]["protoobjects"]:
            if po["mask"].any() and (r["seg"][po["mask"]] == fixed[0]).mean() > 0.5:
                seen.append((po["p_self"], po["p_usable"]))
    assert seen, "the fixed block was never attended"
    ps, pu = np.array(seen).T
    assert np.median(ps) < 0.4 and pu.max() < 0.5


def _check(env: gym.Env, **kw: bool) -> None:
    from gymnasium.utils.env_checker import check_env

    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*is different from the unwrapped version.*")
            check_env(env, **kw)
    finally:
        env.close()


def test_gymnasium_check_env_passes_on_the_wrapper_with_its_default_settings() -> None:
    """Spaces, determinism of reset / step (same seed, same observations and info), and the close
    check, which rebuilds the wrapped env from its spec (SelfPerception records its arguments). The
    render modes are the environment's and are checked by the next test."""
    _check(SelfPerception(gym.make("SelfDiscover-v0")), skip_render_check=True)


def test_gymnasium_check_env_passes_in_full_where_every_render_mode_can_run() -> None:
    env = SelfPerception(gym.make("SelfDiscover-v0"))
    if "human" in env.metadata.get("render_modes", []) and not os.environ.get("DISPLAY"):
        env.close()
        pytest.skip("the env advertises render_mode='human', which needs a display; check_env rebuilds it so")
    _check(env)


def test_the_wrapper_is_rebuilt_from_its_spec_with_its_arguments() -> None:
    config = PerceptionConfig(attention=AttentionConfig(recall_frames=0))
    env = SelfPerception(gym.make("SelfDiscover-v0"), config=config, intrinsic_weight=0.5, timings=True)
    again = env.spec.make()
    try:
        assert isinstance(again, SelfPerception)
        assert again.config == config and again.intrinsic_weight == 0.5 and again.timings
    finally:
        env.close()
        again.close()


def test_timings_only_on_request() -> None:
    env = SelfPerception(gym.make("SelfDiscover-v0"))
    timed = SelfPerception(gym.make("SelfDiscover-v0"), timings=True)
    try:
        _, info = env.reset(seed=0)
        _, timed_info = timed.reset(seed=0)
        assert "timings" not in info["perception"]
        assert set(timed_info["perception"]["timings"]) == set(LAYERS)
        assert all(t >= 0.0 for t in timed_info["perception"]["timings"].values())
        step_info = timed.step(timed.action_space.sample())[-1]
        assert set(step_info["perception"]["timings"]) == set(LAYERS)
    finally:
        env.close()
        timed.close()
    with pytest.raises(ValueError, match="timings must be True or False"):
        SelfPerception(gym.make("SelfDiscover-v0"), timings=cast(Any, "yes"))  # not a bool, on purpose
