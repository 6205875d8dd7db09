"""`selfdisc train`: the pipeline trains, logs the reward parts, checkpoints and evaluates on held-out seeds.

The synthetic env stands in for SelfDiscover + SelfPerception (same observation keys and info layout):
an end effector moves in the image; touching the one movable object raises its P(usable), and the
intrinsic reward is that rise. It checks the training machinery, not perception.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from selfdisc_gym.agents.policies.controllers import HeldAction
from selfdisc_gym.agents.policies.learned import load_policy
from selfdisc_gym.agents.policies.observation import POLICY_KEYS, PolicyObservation
from selfdisc_gym.agents.training.discovery import DiscoveryLog
from selfdisc_gym.agents.training.envs import ControllerAction
from selfdisc_gym.agents.training.scenes import SceneSampler
from selfdisc_gym.agents.training.settings import TrainSettings, command_for
from selfdisc_gym.agents.training.train import train

H, W, K = 120, 160, 6


class SyntheticPerceptionEnv(gym.Env):
    """A point end effector in a 160x120 image; one movable object (label 2) and one sticker (label 3)."""

    def __init__(self, max_steps: int = 60) -> None:
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, (H, W, 3), np.uint8),
                "self_map": spaces.Box(0, 1, (1, H // 5, W // 5), np.float32),
                "objects": spaces.Box(0, 1, (K, 8), np.float32),
                "body_moving": spaces.Box(0, 1, (1,), np.float32),
                "touching": spaces.Box(0, 1, (1,), np.float32),
                "joint_pos": spaces.Box(-np.pi, np.pi, (6,), np.float32),
                "joint_vel": spaces.Box(-2.0, 2.0, (6,), np.float32),
                "ee_uv": spaces.Box(-np.inf, np.inf, (2,), np.float32),
            }
        )
        self.action_space = spaces.Box(-1, 1, (6,), np.float32)
        self.max_steps = max_steps
        self.scenes_seen: list[Any] = []

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        self.scenes_seen.append((options or {}).get("scene"))
        self.ee = np.array([60.0, 85.0])
        self.p_usable = 0.3
        self.t = 0
        return self._obs(np.zeros(6)), self._info(0.0)

    def _obs(self, action: np.ndarray) -> dict:
        objects = np.zeros((K, 8), np.float32)
        objects[0] = [1, 0.5, 0.5, 0.1, 0.1, 0.1, self.p_usable, 0.0]
        return {
            "image": np.zeros((H, W, 3), np.uint8),
            "self_map": np.full((1, H // 5, W // 5), 0.5, np.float32),
            "objects": objects,
            "body_moving": np.array([float(np.abs(action).max() > 0.1)], np.float32),
            "touching": np.array([float(self._touch())], np.float32),
            "joint_pos": np.zeros(6, np.float32),
            "joint_vel": np.asarray(action, np.float32) * 2.0,
            "ee_uv": self.ee.astype(np.float32),
        }

    def _touch(self) -> bool:
        return bool(np.hypot(*(self.ee - [80.0, 60.0])) < 25.0)

    def _info(self, intrinsic: float) -> dict:
        seg = np.zeros((H, W), np.int32)
        seg[50:70, 70:90] = 2
        seg[10:20, 140:150] = 3
        mask = seg == 2
        return {
            "seg": seg,
            "objects": [
                {"label": 2, "name": "box", "kind": "movable", "usable": True},
                {"label": 3, "name": "sticker", "kind": "sticker", "usable": False},
            ],
            "arm_moving": True,
            "touching": [2] if self._touch() else [],
            "perception": {"protoobjects": [{"slot": 0, "id": 0, "mask": mask, "p_usable": self.p_usable}]},
            "intrinsic_reward": intrinsic,
            "intrinsic_terms": {"usability_gain": intrinsic},
        }

    def step(self, action: np.ndarray) -> tuple[dict, float, bool, bool, dict]:
        action = np.clip(np.asarray(action, np.float64), -1, 1)
        self.ee = np.clip(self.ee + 8.0 * action[:2], 0, [W - 1, H - 1])
        before = self.p_usable
        if self._touch():
            self.p_usable = min(0.99, self.p_usable + 0.05)
        intrinsic = self.p_usable - before
        self.t += 1
        return self._obs(action), float(intrinsic), False, self.t >= self.max_steps, self._info(intrinsic)


def synthetic_factory() -> gym.Env:
    return SyntheticPerceptionEnv()


@pytest.fixture(scope="module")
def synthetic_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("train_synthetic")
    settings = TrainSettings(
        timesteps=256,
        out=out,
        n_envs=1,
        action="joint",
        action_repeat=2,
        eval_freq=128,
        checkpoint_freq=128,
        eval_steps=40,
        eval_scenes=("held-out",),
        eval_seeds=(7, 8),
        progress_bar=False,
        hyperparams=(("n_steps", 64), ("batch_size", 32), ("n_epochs", 2)),
    )
    return out, train(settings, factory=synthetic_factory, eval_factory=synthetic_factory)


def test_synthetic_training_writes_model_checkpoints_tensorboard_and_evaluations(
    synthetic_run: tuple[Path, dict],
) -> None:
    out, summary = synthetic_run
    assert (out / "model.zip").is_file()
    assert sorted(p.name for p in (out / "checkpoints").glob("*.zip")) == ["ppo_128_steps.zip", "ppo_256_steps.zip"]
    events = list((out / "tb").rglob("events.out.tfevents.*"))
    assert events and all(e.stat().st_size > 0 for e in events)
    history = json.loads((out / "eval" / "evaluations.json").read_text())
    assert [h["summary"]["timesteps"] for h in history] == [128, 256]
    assert [(r["scene"], r["seed"]) for r in history[0]["runs"]] == [("held-out", 7), ("held-out", 8)]
    assert (out / "eval" / "best_model.zip").is_file()
    assert json.loads((out / "train.json").read_text())["timesteps"] == 256


def test_tensorboard_logs_intrinsic_extrinsic_and_discovery_separately(synthetic_run: tuple[Path, dict]) -> None:
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    out, _ = synthetic_run
    (event_dir,) = {e.parent for e in (out / "tb").rglob("events.out.tfevents.*")}
    acc = EventAccumulator(str(event_dir))
    acc.Reload()
    tags = set(acc.Tags()["scalars"])
    for tag in (
        "reward/intrinsic_step",
        "reward/extrinsic_step",
        "reward/intrinsic_episode",
        "discovery/rate",
        "eval/discovery_rate",
        "reward_terms/usability_gain",
    ):
        assert tag in tags, f"{tag} missing from {sorted(tags)}"
    # the synthetic env's extrinsic part is exactly zero: reward == intrinsic
    assert all(e.value == 0.0 for e in acc.Scalars("reward/extrinsic_step"))


def test_intrinsic_reward_is_nonzero_and_finite(synthetic_run: tuple[Path, dict]) -> None:
    _, summary = synthetic_run
    assert np.isfinite(summary["intrinsic_mean"]) and summary["intrinsic_abs_mean"] > 0


def test_load_policy_acts_on_the_perception_observation(synthetic_run: tuple[Path, dict]) -> None:
    out, _ = synthetic_run
    env = SyntheticPerceptionEnv()
    policy = load_policy(out / "model.zip", env)
    assert isinstance(policy.controller, HeldAction) and policy.controller.repeat == 2  # read back from the model
    obs, _ = env.reset(seed=3)
    action = policy(obs)
    assert action.shape == (6,) and action.dtype == np.float32 and np.all(np.isfinite(action))
    policy.reset()
    assert np.array_equal(action, policy(obs)), "deterministic actions expected"


def test_load_policy_rejects_a_missing_file_and_a_non_model(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="no model file"):
        load_policy(tmp_path / "absent.zip", SyntheticPerceptionEnv())
    (tmp_path / "junk.zip").write_text("not a zip")
    with pytest.raises(ValueError, match="not a Stable-Baselines3 model"):
        load_policy(tmp_path / "junk.zip", SyntheticPerceptionEnv())


def test_policy_observation_keeps_the_perception_keys_and_rescales_proprioception() -> None:
    env = PolicyObservation(SyntheticPerceptionEnv())
    assert set(env.observation_space.spaces) == set(POLICY_KEYS)
    obs, _ = env.reset(seed=0)
    assert "image" not in obs
    assert obs["self_map"].shape == (1, 12, 16) and np.allclose(obs["self_map"], 0.5)  # 2x2 pooled
    assert np.allclose(obs["ee_uv"], [60 / W, 85 / H])
    obs, *_ = env.step(np.full(6, 0.5, np.float32))
    assert np.allclose(obs["joint_vel"], 0.5)  # 1.0 rad/s of a +-2 rad/s box
    assert all(v.dtype == np.float32 and env.observation_space[k].contains(v) for k, v in obs.items())


def test_policy_observation_rejects_a_missing_key_and_a_pooling_that_does_not_divide() -> None:
    with pytest.raises(ValueError, match="missing"):
        PolicyObservation(SyntheticPerceptionEnv(), keys=("self_map", "depth"))
    with pytest.raises(ValueError, match="map_pool"):
        PolicyObservation(SyntheticPerceptionEnv(), map_pool=5)  # 24x32 nodes


def test_policy_observation_pools_the_self_map_by_block_means() -> None:
    env = PolicyObservation(SyntheticPerceptionEnv(), keys=("self_map",), map_pool=2)
    grid = np.zeros((1, 24, 32), np.float32)
    grid[0, 0, 0] = 1.0  # one node of the first 2x2 block
    grid[0, 2:4, 4:6] = 0.8  # a whole block
    pooled = env.observation({"self_map": grid})["self_map"]
    assert pooled.shape == (1, 12, 16)
    assert np.isclose(pooled[0, 0, 0], 0.25) and np.isclose(pooled[0, 1, 2], 0.8)
    assert np.isclose(pooled.sum(), 0.25 + 0.8)


def test_discovery_log_counts_the_touched_object_once_and_the_step_it_happened() -> None:
    env = DiscoveryLog(SyntheticPerceptionEnv())
    env.reset(seed=0)
    # from (60, 85) into 25 px of (80, 60) in one step; P(usable) rises 0.05 per step in contact
    infos = [env.step(np.array([1, -0.6, 0, 0, 0, 0], np.float32))[-1] for _ in range(12)]
    first = next(i for i, info in enumerate(infos) if info["discovery"]["discovered"] == 1)
    assert infos[first - 1]["discovery"]["steps_to_all"] is None
    assert infos[-1]["discovery"] == {
        "discovered": 1,
        "total": 1,
        "rate": 1.0,
        "false": 0,
        "steps_to_all": first + 1,
        "steps": 12,
    }
    assert "perception" not in infos[-1] and "seg" not in infos[-1]


def test_scene_sampler_draws_the_same_scenes_for_the_same_seed() -> None:
    def draws(seed: int) -> list:
        env = SceneSampler(SyntheticPerceptionEnv(), ["a", "b", "c"])
        env.reset(seed=seed)
        for _ in range(7):
            env.reset()
        return env.unwrapped.scenes_seen

    assert draws(1) == draws(1)
    assert set(draws(1)) <= {"a", "b", "c"} and len(set(draws(1))) > 1


def test_command_for_lists_only_changed_options() -> None:
    settings = TrainSettings(timesteps=5000, scenes=("random",), reward_terms=None, hyperparams=(("n_steps", 64),))
    assert (
        command_for(settings)
        == "selfdisc train --timesteps 5000 --scenes random --reward-terms wrapper --hp n_steps=64"
    )


def test_a_held_action_is_applied_for_repeat_frames_and_the_reward_parts_summed() -> None:
    env = ControllerAction(SyntheticPerceptionEnv(), HeldAction(spaces.Box(-1, 1, (6,), np.float32), 3))
    env.reset(seed=0)
    obs, reward, _, _, info = env.step(np.array([1, -0.6, 0, 0, 0, 0], np.float32))
    assert np.allclose(obs["ee_uv"], [60 + 24, 85 - 3 * 4.8])  # three frames of 8 px, 4.8 px
    assert np.isclose(reward, 0.15) and np.isclose(info["intrinsic_reward"], 0.15)  # three touches of +0.05
    assert np.isclose(info["intrinsic_terms"]["usability_gain"], 0.15)
    assert info["option_frames"] == 3
    with pytest.raises(ValueError, match="repeat"):
        HeldAction(spaces.Box(-1, 1, (6,), np.float32), 0)


def test_learned_policy_holds_each_decision_for_action_repeat_calls() -> None:
    from selfdisc_gym.agents.policies.learned import LearnedPolicy

    class Counter:
        action_space = spaces.Box(-1, 1, (6,), np.float32)
        calls = 0

        def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
            self.calls += 1
            return np.full(6, self.calls / 10, np.float32), None

    policy = LearnedPolicy(Counter(), None, HeldAction(Counter.action_space, 3))
    actions = [policy({})[0] for _ in range(7)]
    assert np.allclose(actions, [0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.3])
    policy.reset()
    assert np.isclose(policy({})[0], 0.4)


def test_reward_overrides_switch_exactly_the_named_terms_and_set_weights() -> None:
    from selfdisc_gym.agents.training.rewards import apply_reward_overrides
    from selfdisc_gym.wrappers import PerceptionConfig

    base = PerceptionConfig()
    config = apply_reward_overrides(base, ["usable_info", "certain_bonus"], {"self_info": 2.5})
    r = config.reward
    assert (r.use_self_info, r.use_usable_info, r.use_certain_bonus, r.use_touch_novelty) == (False, True, True, False)
    assert r.w_self_info == 2.5 and r.w_usable_info == base.reward.w_usable_info
    assert config.visual_field == base.visual_field  # only the reward changes
    with pytest.raises(ValueError, match="unknown"):
        apply_reward_overrides(base, ["curiosity"], {})
    with pytest.raises(ValueError, match="finite"):
        apply_reward_overrides(base, None, {"self_info": float("nan")})


# ------------------------------------------------------------------ the real env and perception wrapper


@pytest.fixture(scope="module")
def real_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A few hundred steps of `selfdisc train` on SelfDiscover-v0 with two SubprocVecEnv workers."""
    from selfdisc_gym.agents.cli import main

    out = tmp_path_factory.mktemp("train_real")
    code = main(
        [
            "train",
            "--action",
            "hand",
            "--timesteps",
            "256",
            "--out",
            str(out),
            "--n-envs",
            "2",
            "--episode-steps",
            "64",
            "--action-repeat",
            "2",
            "--eval-scenes",
            "paper-6",
            "--eval-seeds",
            "1000",
            "--eval-steps",
            "60",
            "--eval-freq",
            "128",
            "--checkpoint-freq",
            "128",
            "--no-progress",
            # the self map's information changes every frame; usability needs a whole contact to change,
            # which 64-frame episodes of hand targets rarely give since Eq. 5 reads the contact's outcome
            "--reward-terms",
            "self_info,usable_info,certain_bonus",
            "--hp",
            "n_steps=64",
            "--hp",
            "batch_size=64",
            "--hp",
            "n_epochs=2",
        ]
    )
    assert code == 0
    return out


@pytest.mark.slow
def test_real_training_writes_logs_checkpoints_and_held_out_evaluation(real_run: Path) -> None:
    out = real_run
    assert (out / "model.zip").is_file()
    assert {p.name for p in (out / "checkpoints").glob("*.zip")} >= {"ppo_128_steps.zip", "ppo_256_steps.zip"}
    assert list((out / "tb").rglob("events.out.tfevents.*"))
    history = json.loads((out / "eval" / "evaluations.json").read_text())
    assert [h["summary"]["timesteps"] for h in history] == [128, 256]
    run = history[-1]["runs"][0]
    assert (run["scene"], run["seed"], run["total"]) == ("paper-6", 1000, 1)  # paper-6: one movable object
    assert 0 < run["steps"] <= 60


@pytest.mark.slow
def test_real_training_intrinsic_reward_is_nonzero_and_finite_and_extrinsic_zero(real_run: Path) -> None:
    summary = json.loads((real_run / "train.json").read_text())
    assert summary["timesteps"] == 256
    assert np.isfinite(summary["intrinsic_mean"]) and summary["intrinsic_abs_mean"] > 0
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    (event_dir,) = {e.parent for e in (real_run / "tb").rglob("events.out.tfevents.*")}
    acc = EventAccumulator(str(event_dir))
    acc.Reload()
    assert all(e.value == 0.0 for e in acc.Scalars("reward/extrinsic_step"))  # SelfDiscover's reward is 0
    intrinsic = [e.value for e in acc.Scalars("reward/intrinsic_step")]
    assert all(np.isfinite(intrinsic)) and any(v != 0 for v in intrinsic)
    assert "discovery/rate" in acc.Tags()["scalars"]


@pytest.mark.slow
def test_trained_model_plugs_into_the_evaluation_as_a_policy(real_run: Path) -> None:
    import gymnasium as gym
    from selfdisc_gym.agents.evaluation.episode import run_episode
    from selfdisc_gym.agents.policies import make_policy
    from selfdisc_gym.agents.policies.hand import HandTarget
    from selfdisc_gym.wrappers import SelfPerception

    env = SelfPerception(gym.make("selfdisc_gym:SelfDiscover-v0", max_episode_steps=30))
    try:
        policy = make_policy(str(real_run / "model.zip"), env, seed=0)
        assert isinstance(policy.controller, HandTarget) and policy.controller.repeat == 2  # --action hand
        record = run_episode(env, policy, "paper-7", 5, 30)
    finally:
        env.close()
    assert record["n_steps"] == 30
