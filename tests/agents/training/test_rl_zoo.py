"""The rl-zoo3 hyperparameter file (hyperparams/ppo.yml) matches `selfdisc train` and builds the real env."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

#: the repository's root (tests/agents/training/ is three levels below it)
ROOT = Path(__file__).resolve().parents[3]


def _zoo_scalars(text: str) -> dict[str, str]:
    """Top-level scalar hyperparameters of the SelfDiscover-v0 block of an rl-zoo3 yml (no yaml needed)."""
    import re

    return dict(re.findall(r"^  (\w+): (.+)$", text, flags=re.MULTILINE))


def test_rl_zoo_hyperparameters_match_selfdisc_train_defaults() -> None:
    import ast

    from selfdisc_gym.agents.training.settings import TrainSettings, hyperparams_for

    text = (ROOT / "hyperparams" / "ppo.yml").read_text()
    scalars = _zoo_scalars(text)
    from selfdisc_gym.agents.training.settings import policy_class

    assert scalars["policy"].strip("'\"") == policy_class(TrainSettings(policy_net="mlp")) == "MultiInputPolicy"
    for name, value in hyperparams_for(TrainSettings()).items():  # PPO's, with the default action's overrides
        if name == "policy_kwargs":
            zoo = eval(ast.literal_eval(scalars[name]), {"dict": dict})  # "dict(...)" as rl-zoo3 reads it
            assert zoo == value
        else:
            assert float(scalars[name].replace("!!float ", "")) == float(value), name
    d = TrainSettings()
    assert d.action == "reach"  # the chain below is the reach pipeline
    assert float(scalars["n_timesteps"].replace("!!float ", "")) == d.timesteps
    assert int(scalars["n_envs"]) == d.n_envs
    for line in (
        "selfdisc_gym.agents.training.rewards.perception_with_reward",
        f"terms: {list(d.reward_terms)!r}".replace("'", '"'),
        "selfdisc_gym.agents.training.envs.controlled",
        "selfdisc_gym.agents.policies.observation.PolicyObservation",
        f"max_episode_steps: {d.episode_steps}",
        "scenes: " + repr(list(d.scenes)).replace("'", '"'),
    ):
        assert line in text, line


def test_rl_zoo_hyperparameter_file_loads_in_rl_zoo3() -> None:
    pytest.importorskip("rl_zoo3", reason="rl_zoo3 is optional; not installed")
    import yaml
    from rl_zoo3.utils import get_wrapper_class

    conf = yaml.safe_load((ROOT / "hyperparams" / "ppo.yml").read_text())["SelfDiscover-v0"]
    assert get_wrapper_class(conf) is not None


def _zoo_wrappers(text: str) -> list[tuple[str, dict[str, Any]]]:
    """The env_wrapper list of the yml: (dotted name, kwargs) in order (values are JSON in this file)."""
    import re

    block = text.split("  env_wrapper:\n", 1)[1]
    wrappers: list[tuple[str, dict[str, Any]]] = []
    for line in block.splitlines():
        if m := re.fullmatch(r"    - ([\w.]+):?", line):
            wrappers.append((m.group(1), {}))
        elif m := re.fullmatch(r"        (\w+): (.+)", line):
            wrappers[-1][1][m.group(1)] = json.loads(m.group(2))
        else:
            break
    return wrappers


def test_rl_zoo_wrapper_chain_builds_and_steps_the_real_env() -> None:
    """What rl-zoo3 does with the yml's env_wrapper list, without rl-zoo3: import each, apply in order."""
    import importlib

    import gymnasium as gym

    text = (ROOT / "hyperparams" / "ppo.yml").read_text()
    env = gym.make("selfdisc_gym:SelfDiscover-v0")
    for dotted, kwargs in _zoo_wrappers(text):
        module, name = dotted.rsplit(".", 1)
        env = getattr(importlib.import_module(module), name)(env, **kwargs)
    try:
        assert env.action_space == gym.spaces.Discrete(7)  # six working-memory slots and the sweep
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        obs, reward, _, _, info = env.step(6)
        assert np.isfinite(float(reward)) and info["discovery"]["steps"] == info["option_frames"] > 20  # one sweep
    finally:
        env.close()
