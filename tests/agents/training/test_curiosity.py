"""The reward families of `selfdisc train`: settings, push novelty in the training env, RND, bit-reproducibility."""

from __future__ import annotations

import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from selfdisc_gym.agents.training.curiosity import RND, RNDReward, flat_size, flatten
from selfdisc_gym.agents.training.envs import ControllerAction
from selfdisc_gym.agents.training.scenes import SceneSampler, expand_suites
from selfdisc_gym.agents.training.settings import (
    TrainSettings,
    command_for,
    novelty_weight,
    perception_config,
    training_scenes,
)
from selfdisc_gym.agents.training.train import train

from selfdisc_gym.scenes import suite_names

from .test_train import SyntheticPerceptionEnv


def test_training_defaults_to_the_proc_train_suite_and_validates_on_proc_val() -> None:
    settings = TrainSettings()
    assert training_scenes(settings) == tuple(suite_names("proc-train"))
    assert all(s.startswith("proc-val-") for s in settings.eval_scenes)
    assert not any(s.startswith(("proc-test", "paper")) for s in training_scenes(settings) + settings.eval_scenes)
    both = TrainSettings(scenes=("paper-1", "proc-train-3"))
    assert training_scenes(both)[-1] == "paper-1" and len(training_scenes(both)) == 1001
    assert training_scenes(TrainSettings(suite=None, scenes=("random",))) == ("random",)
    with pytest.raises(ValueError, match="--suite none"):
        training_scenes(TrainSettings(suite=None))
    assert command_for(TrainSettings(suite=None, scenes=("random",))) == "selfdisc train --suite none --scenes random"


def test_suite_and_reward_options_parse_and_reject() -> None:
    import argparse

    from selfdisc_gym.agents.cli.train import add_arguments, settings_from_args

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    settings = settings_from_args(parser.parse_args(["--suite", "none", "--scenes", "random", "--reward", "rnd"]))
    assert (settings.suite, settings.scenes, settings.reward) == (None, ("random",), "rnd")
    assert settings_from_args(parser.parse_args([])) == TrainSettings()
    for bad in (["--suite", "proc-tset"], ["--reward", "icm"]):
        with pytest.raises(SystemExit):
            parser.parse_args(bad)


def test_belief_reward_pays_discoveries_only_and_rnd_switches_every_term_off() -> None:
    belief = perception_config(TrainSettings()).reward
    assert belief.use_certain_bonus and belief.certain_thresholds == (0.5,)  # P(usable) crossing 1/2, once per id
    assert not (belief.use_usable_info or belief.use_self_info or belief.use_touch_novelty or belief.use_new_knowledge)
    assert novelty_weight(TrainSettings()) == 0.2
    assert novelty_weight(TrainSettings(reward_weights=(("push_novelty", 0.5),))) == 0.5
    rnd = perception_config(TrainSettings(reward="rnd")).reward
    assert not any(getattr(rnd, f"use_{t}") for t in ("self_info", "usable_info", "certain_bonus", "new_knowledge"))
    assert novelty_weight(TrainSettings(reward="rnd")) == 0.0
    paper = perception_config(TrainSettings(reward_terms=("usable_info", "certain_bonus"))).reward
    assert (paper.use_usable_info, paper.use_new_knowledge) == (True, False)
    assert novelty_weight(TrainSettings(reward_terms=("usable_info", "certain_bonus"))) == 0.0
    with pytest.raises(ValueError, match="unknown"):
        perception_config(TrainSettings(reward_terms=("curiosity",)))
    with pytest.raises(ValueError, match="reward must be one of"):
        perception_config(TrainSettings(reward="icm"))


def test_a_suite_name_in_the_scene_sampler_stands_for_its_scenes() -> None:
    assert expand_suites(("proc-val", "paper-1")) == (*suite_names("proc-val"), "paper-1")
    env = SceneSampler(SyntheticPerceptionEnv(), ["proc-val"])
    env.reset(seed=0)
    for _ in range(5):
        env.reset()
    assert all(s.startswith("proc-val-") for s in env.unwrapped.scenes_seen)


class _Pushes:
    """A controller stand-in: decision i < K is one frame; ids fixed per slot."""

    decision_space: spaces.Discrete = spaces.Discrete(7)
    done = True

    def reset(self, seed: int | None = None) -> None: ...

    def start(self, decision: int, obs: dict) -> int:
        return int(decision)

    def act(self, obs: dict) -> np.ndarray:
        return np.zeros(6, np.float32)


class _WithIds(gym.Wrapper):
    protoobject_ids = np.array([5, 6, -1, -1, -1, -1])


def test_push_novelty_pays_one_over_sqrt_of_earlier_pushes_of_the_target_id() -> None:
    env = ControllerAction(_WithIds(SyntheticPerceptionEnv()), _Pushes(), remember_pushes=True, novelty_weight=0.5)
    env.reset(seed=0)
    infos = [env.step(a) for a in (0, 0, 1, 2, 6)]
    novelty = [info["reward_terms"]["push_novelty"] for *_, info in infos]
    assert novelty == pytest.approx([1.0, 1 / np.sqrt(2), 1.0, 0.0, 0.0])
    assert [info["push_target"] for *_, info in infos] == [5, 5, 6, -1, -1]
    for (_, reward, _, _, info), n in zip(infos, novelty, strict=True):
        # the synthetic env pays nothing here (the hand does not move), so the reward is the novelty alone
        assert reward == pytest.approx(0.5 * n) and info["intrinsic_reward"] == pytest.approx(0.5 * n)
    env.reset(seed=1)
    assert env.step(0)[-1]["reward_terms"]["push_novelty"] == 1.0  # counts are per episode
    with pytest.raises(ValueError, match="remember_pushes"):
        ControllerAction(SyntheticPerceptionEnv(), _Pushes(), novelty_weight=0.1)
    with pytest.raises(ValueError, match="novelty_weight"):
        ControllerAction(_WithIds(SyntheticPerceptionEnv()), _Pushes(), True, novelty_weight=-1.0)


class _UsableSlot(gym.Wrapper):
    """Slot 1's protoobject (id 6) is believed usable: P(usable) = 0.8 in its object row."""

    protoobject_ids = np.array([5, 6, -1, -1, -1, -1])

    def _mark(self, obs: dict) -> dict:
        objects = np.array(obs["objects"], copy=True)
        objects[1, 6] = 0.8
        return {**obs, "objects": objects}

    def reset(self, **kwargs):
        obs, info = self.env.reset(**kwargs)
        return self._mark(obs), info

    def step(self, action):
        obs, *rest = self.env.step(action)
        return (self._mark(obs), *rest)


def test_push_novelty_pays_nothing_for_pushing_a_protoobject_believed_usable() -> None:
    env = ControllerAction(_UsableSlot(SyntheticPerceptionEnv()), _Pushes(), remember_pushes=True, novelty_weight=0.5)
    env.reset(seed=0)
    infos = [env.step(a) for a in (1, 0, 1)]
    assert [info["reward_terms"]["push_novelty"] for *_, info in infos] == pytest.approx([0.0, 1.0, 0.0])
    assert [info["push_target"] for *_, info in infos] == [6, 5, 6]


def test_reward_thresholds_set_the_certain_bonus_levels_and_are_checked() -> None:
    assert perception_config(TrainSettings(reward_thresholds=(0.5, 0.7))).reward.certain_thresholds == (0.5, 0.7)
    assert perception_config(TrainSettings(reward_thresholds=None)).reward.certain_thresholds == (0.5, 0.9)
    import argparse

    from selfdisc_gym.agents.cli.train import add_arguments, settings_from_args

    parser = argparse.ArgumentParser()
    add_arguments(parser)
    assert settings_from_args(parser.parse_args(["--reward-thresholds", "0.5,0.8"])).reward_thresholds == (0.5, 0.8)
    assert settings_from_args(parser.parse_args([])).reward_thresholds == (0.5,)
    assert settings_from_args(parser.parse_args(["--reward-thresholds", "default"])).reward_thresholds is None
    with pytest.raises(ValueError, match="reward thresholds"):
        perception_config(TrainSettings(reward_thresholds=(1.5,)))
    from selfdisc_gym.agents import checks

    for bad in ((0.0,), (0.5, float("nan"))):
        with pytest.raises(ValueError, match="--reward-thresholds"):
            checks.train_settings(TrainSettings(reward_thresholds=bad), scenes=False)


def test_rnd_pays_less_for_an_observation_seen_often_than_for_a_new_one() -> None:
    rnd = RND(8, seed=0)
    rng = np.random.default_rng(0)
    seen = rng.normal(size=(2, 8))
    for _ in range(300):
        rnd.step(seen)
    new = seen + 3.0 * rng.normal(size=(2, 8))
    assert rnd.errors(new).min() > 5 * rnd.errors(seen).max()


def test_rnd_is_a_function_of_its_seed() -> None:
    x = np.random.default_rng(1).normal(size=(4, 5))
    a, b, c = RND(5, seed=3), RND(5, seed=3), RND(5, seed=4)
    out_a = [a.step(x)[1] for _ in range(3)]
    out_b = [b.step(x)[1] for _ in range(3)]
    np.testing.assert_array_equal(out_a, out_b)
    assert not np.array_equal(out_a[0], c.step(x)[1])
    with pytest.raises(ValueError, match=r"\(n, 5\)"):
        a.step(np.zeros((2, 4)))


def test_rnd_reward_wrapper_adds_the_scaled_error_and_reports_it() -> None:
    from selfdisc_gym.agents.policies.observation import PolicyObservation
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = RNDReward(DummyVecEnv([lambda: PolicyObservation(SyntheticPerceptionEnv())]), seed=0, weight=2.0)
    obs = venv.reset()
    assert flatten(obs, 1).shape == (1, flat_size(venv.observation_space))
    venv.step_async(np.zeros((1, 6), np.float32))
    _, rewards, _, infos = venv.step_wait()
    # the synthetic env pays P(usable) gains only while touching; the hand starts away from the object
    assert rewards[0] == pytest.approx(2.0 * infos[0]["intrinsic_reward"], rel=1e-6)
    assert infos[0]["reward_terms"]["rnd"] > 0


def _weights(path: Path) -> bytes:
    with zipfile.ZipFile(path) as archive:
        return archive.read("policy.pth")


@pytest.mark.parametrize("reward", ["belief", "rnd"])
def test_training_is_bit_reproducible_for_a_fixed_seed(tmp_path: Path, reward: str) -> None:
    def run(out: Path, seed: int) -> bytes:
        settings = TrainSettings(
            timesteps=128,
            out=out,
            seed=seed,
            n_envs=1,
            action="joint",
            reward=reward,
            eval_freq=0,
            checkpoint_freq=64,
            eval_steps=10,
            eval_scenes=("held-out",),
            progress_bar=False,
            hyperparams=(("n_steps", 32), ("batch_size", 16), ("n_epochs", 2)),
        )
        train(settings, factory=SyntheticPerceptionEnv, eval_factory=SyntheticPerceptionEnv)
        return _weights(out / "checkpoints" / "ppo_64_steps.zip")

    first, again, other = run(tmp_path / "a", 0), run(tmp_path / "b", 0), run(tmp_path / "c", 1)
    assert first == again
    assert first != other


@pytest.mark.slow
def test_real_training_on_the_suite_is_bit_reproducible(tmp_path: Path) -> None:
    """Two short `selfdisc train` runs (reach options, slot scorer, belief reward, two subprocess workers on
    proc-train) with the same seed write identical weights at the checkpoint."""
    from selfdisc_gym.agents.cli import main

    def run(out: Path) -> bytes:
        args = ["train", "--policy-net", "slot", "--timesteps", "16", "--out", str(out), "--episode-steps", "120"]
        args += ["--eval-scenes", "proc-val-0", "--eval-steps", "30", "--eval-freq", "0", "--checkpoint-freq", "16"]
        args += ["--no-progress", "--hp", "n_steps=8", "--hp", "batch_size=8", "--hp", "n_epochs=2"]
        assert main(args) == 0
        return _weights(out / "checkpoints" / "ppo_16_steps.zip")

    assert run(tmp_path / "a") == run(tmp_path / "b")
