"""rl-zoo3 (hyperparams/ppo.yml, `SelfDiscoverReach-v0`): the same agent as `selfdisc train`, and it runs.

The last test trains a few decisions with ``python -m rl_zoo3.train --eval-freq`` (it must finish and log
episode statistics: the monitor file has rows) and replays the model with ``python -m rl_zoo3.enjoy``.
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.agents.training import zoo
from selfdisc_gym.agents.training.envs import SelfDiscoverFactory, policy_env
from selfdisc_gym.agents.training.settings import (
    TrainSettings,
    frames_per_action,
    hyperparams_for,
    novelty_weight,
    perception_config,
    policy_class,
    policy_keys,
    training_scenes,
)

#: the repository's root (tests/agents/training/ is three levels below it)
ROOT = Path(__file__).resolve().parents[3]
YML = ROOT / "hyperparams" / "ppo.yml"


def _conf() -> dict[str, Any]:
    yaml = pytest.importorskip("yaml")
    conf = yaml.safe_load(YML.read_text())
    assert list(conf) == [zoo.ENV_ID]
    return dict(conf[zoo.ENV_ID])


def test_rl_zoo_hyperparameters_match_selfdisc_train_defaults() -> None:
    conf = _conf()
    d = TrainSettings()
    assert conf["policy"] == policy_class(TrainSettings(policy_net="mlp")) == "MultiInputPolicy"
    for name, value in hyperparams_for(d).items():  # PPO's, with the default action's overrides
        if name == "policy_kwargs":
            assert eval(conf[name], {"dict": dict}) == value  # "dict(...)", as rl-zoo3 reads it
        else:
            assert float(conf[name]) == float(value), name
    assert float(conf["n_timesteps"]) == d.timesteps and int(conf["n_envs"]) == d.n_envs
    assert conf["env_kwargs"] == {
        "episode_steps": d.episode_steps,
        "scenes": list(d.scenes),
        "reward_terms": list(d.reward_terms or ()),
        "action": d.action,
    }
    # nothing of the stack is left to rl-zoo3's env_wrapper list, which would sit on top of its Monitor
    assert "env_wrapper" not in conf


def test_registered_env_is_the_selfdisc_train_stack_step_for_step() -> None:
    """`SelfDiscoverReach-v0` with the yml's keywords equals the stack `selfdisc train` builds, bit for bit."""
    d = TrainSettings()
    kwargs: dict[str, Any] = {**_conf()["env_kwargs"], "episode_steps": 90}  # typed: make()'s keywords vary
    ours = gym.make(zoo.ENV_ID, **kwargs)
    factory = SelfDiscoverFactory(training_scenes(d), 90, perception_config(d), d.intrinsic_weight)
    repeat = frames_per_action(d.action, d.action_repeat)
    theirs = policy_env(factory(), d.action, policy_keys(d), repeat, novelty_weight(d))
    try:
        assert ours.action_space == theirs.action_space == gym.spaces.Discrete(7)  # six slots and the sweep
        assert ours.observation_space == theirs.observation_space
        a, _ = ours.reset(seed=3)
        b, _ = theirs.reset(seed=3)
        for decision in (6, 0):
            for key in b:
                np.testing.assert_array_equal(a[key], b[key], err_msg=key)
            a, ra, _, trunc_a, info_a = ours.step(decision)
            b, rb, _, trunc_b, info_b = theirs.step(decision)
            assert ra == rb and trunc_a == trunc_b and info_a["option_frames"] == info_b["option_frames"] > 0
    finally:
        ours.close()
        theirs.close()


def test_registered_env_rejects_bad_keywords_naming_them() -> None:
    with pytest.raises(ValueError, match="episode_steps"):
        zoo.make_training_env(episode_steps=0)
    with pytest.raises(ValueError, match="scenes"):
        zoo.make_training_env(scenes="paper-1")
    with pytest.raises(ValueError, match="reward_terms"):
        zoo.make_training_env(reward_terms="usable_info")


def _zoo(module: str, *args: str, cwd: Path) -> str:
    cmd = [sys.executable, "-m", module, "--algo", "ppo", "--gym-packages", zoo.__name__, "--env", zoo.ENV_ID, *args]
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    return done.stdout


def test_rl_zoo3_trains_with_evaluation_logs_episodes_and_replays(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is a test dependency (pip install -e '.[test]')")
    logs = tmp_path / "logs"
    out = _zoo(
        "rl_zoo3.train",
        *("--conf-file", str(YML), "--vec-env", "dummy", "--seed", "0", "-n", "16", "-f", str(logs)),
        *("--eval-freq", "8", "--eval-episodes", "1", "--verbose", "1", "--log-interval", "1"),
        *("--hyperparams", "n_envs:1", "n_steps:8", "batch_size:8", "n_epochs:1"),
        *("--env-kwargs", "episode_steps:60"),  # two decisions or less per episode
        cwd=tmp_path,
    )
    run = logs / "ppo" / f"{zoo.ENV_ID}_1"
    assert "ep_rew_mean" in out and "Eval num_timesteps=16" in out
    with open(run / "0.monitor.csv") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    # every decision is counted once, in finished episodes of at most 60 frames' worth of decisions
    assert len(rows) >= 4 and all(1 <= int(r["l"]) <= 60 for r in rows)
    assert sum(int(r["l"]) for r in rows) <= 16
    assert np.isfinite([float(r["r"]) for r in rows]).all()
    with np.load(run / "evaluations.npz") as ev:
        assert list(ev["timesteps"]) == [8, 16]
    assert (run / f"{zoo.ENV_ID}.zip").stat().st_size > 10_000

    pytest.importorskip("requests", reason="rl_zoo3.enjoy imports requests (undeclared by rl_zoo3)")
    replay = _zoo("rl_zoo3.enjoy", "-f", str(logs), "--exp-id", "1", "-n", "6", "--no-render", cwd=tmp_path)
    assert "Loading" in replay and "Episode Reward" in replay
