"""Behaviour cloning of `systematic` (training/imitation.py): the teacher read from the observation, the
returns the critic is fitted to, the cloning itself, and the settings it needs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from selfdisc_gym.agents import checks
from selfdisc_gym.agents.policies.systematic import SystematicConfig, choose
from selfdisc_gym.agents.training.imitation import (
    clone,
    discounted_returns,
    record_demonstrations,
    teacher_choice,
    teacher_options,
)
from selfdisc_gym.agents.training.settings import TrainSettings, imitation

K = 6


def _row(valid: float = 1.0, area: float = 0.01, p_self: float = 0.1, p_usable: float = 0.3) -> list[float]:
    side = float(np.sqrt(area))
    return [valid, 0.5, 0.5, side, side, p_self, p_usable, 0.0]


def _obs(rows: list[list[float]], pushes: list[int]) -> dict[str, np.ndarray]:
    objects = np.zeros((K, 8), np.float32)
    if rows:
        objects[: len(rows)] = rows
    pushed = np.zeros(K, np.float32)
    pushed[: len(pushes)] = np.minimum(pushes, 3) / 3.0
    return {"objects": objects, "pushed": pushed}


def test_teacher_pushes_the_first_unpushed_candidate_and_skips_arm_discovered_and_background() -> None:
    rows = [_row(p_self=0.9), _row(p_usable=0.9), _row(area=0.3), _row(), _row()]
    obs = _obs(rows, [0, 0, 0, 1, 0])
    assert teacher_choice(obs, last_was_sweep=False) == 4  # 3 was pushed once; 0-2 are arm, found, table


def test_teacher_retries_only_after_a_sweep_and_sweeps_once_all_had_their_pushes() -> None:
    obs = _obs([_row(), _row()], [1, 1])
    assert teacher_choice(obs, last_was_sweep=False) == K  # a retry waits for a sweep
    assert teacher_choice(obs, last_was_sweep=True) == 0
    assert teacher_choice(_obs([_row(), _row()], [2, 2]), last_was_sweep=True) == K  # max_pushes reached
    assert teacher_choice(_obs([], []), last_was_sweep=True) == K  # nothing attended


def test_teacher_agrees_with_the_systematic_rule_when_ids_follow_the_slots() -> None:
    rng = np.random.default_rng(3)
    config = SystematicConfig()
    for _ in range(200):
        n = int(rng.integers(0, K + 1))
        rows = [
            _row(p_self=float(rng.random()), p_usable=float(rng.random()), area=float(rng.random() * 0.3))
            for _ in range(n)
        ]
        pushes = [int(p) for p in rng.integers(0, 3, n)]
        obs = _obs(rows, pushes)
        sweep = bool(rng.random() < 0.5)
        ids = np.array([i if i < n else -1 for i in range(K)])
        expected = choose(obs["objects"], ids, {i: pushes[i] for i in range(n)}, sweep, config)
        assert teacher_choice(obs, sweep) == expected


def test_teacher_options_are_every_candidate_with_the_fewest_pushes_its_choice_first() -> None:
    obs = _obs([_row(), _row(p_self=0.9), _row(), _row()], [1, 0, 0, 0])
    assert teacher_options(obs, last_was_sweep=False) == [2, 3]
    assert teacher_choice(obs, last_was_sweep=False) == 2
    assert teacher_options(_obs([_row(), _row()], [1, 1]), last_was_sweep=False) == [K]
    assert teacher_options(_obs([_row(), _row()], [1, 1]), last_was_sweep=True) == [0, 1]


def test_teacher_needs_the_pushes_in_the_observation() -> None:
    with pytest.raises(ValueError, match="pushed.*policy-net slot"):
        teacher_choice({"objects": np.zeros((K, 8), np.float32)}, True)


def test_discounted_returns_restart_after_an_episode_end() -> None:
    rewards = np.array([[1.0, 0.0], [2.0, 1.0], [3.0, 1.0]])
    dones = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]])
    returns = discounted_returns(rewards, dones, 0.5)
    np.testing.assert_allclose(returns[:, 0], [1.0 + 0.5 * 2.0, 2.0, 3.0])
    np.testing.assert_allclose(returns[:, 1], [0.0 + 0.5 * (1.0 + 0.5 * 1.0), 1.5, 1.0])


class _SlotEnv(gym.Env):
    """Observation of the slot scorer, one decision per step: the best move is the teacher's."""

    def __init__(self) -> None:
        self.observation_space = spaces.Dict(
            {
                "objects": spaces.Box(0.0, 1.0, (K, 8), np.float32),
                "pushed": spaces.Box(0.0, 1.0, (K,), np.float32),
                "swept": spaces.Box(0.0, 1.0, (1,), np.float32),
                "touching": spaces.Box(0.0, 1.0, (1,), np.float32),
            }
        )
        self.action_space = spaces.Discrete(K + 1)
        self.rng = np.random.default_rng(0)
        self.t = 0

    def _draw(self) -> dict[str, np.ndarray]:
        # which options the rule ranks first is a function of what the slots hold: candidates never pushed
        # (or none, then the sweep), the others the arm, discovered, or pushed twice already
        n = int(self.rng.integers(1, K + 1))
        rows, pushes = [], []
        for _ in range(n):
            kind = int(self.rng.integers(0, 3))
            rows.append(_row(p_self=0.9 if kind == 0 else 0.1, p_usable=0.9 if kind == 1 else 0.2))
            rows[-1][1:3] = self.rng.random(2).tolist()
            pushes.append(2 if kind == 2 else 0)
        if self.rng.random() < 0.8:  # one to three candidates never pushed: any of them follows the rule
            for slot in self.rng.choice(n, size=min(n, int(self.rng.integers(1, 4))), replace=False):
                rows[int(slot)][5:7] = [0.1, 0.2]
                pushes[int(slot)] = 0
        obs = _obs(rows, pushes)
        obs["touching"] = np.zeros(1, np.float32)
        obs["swept"] = np.ones(1, np.float32)  # as after a sweep: the rule's options are those of _draw
        self.obs = obs
        return obs

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        if seed is not None:
            self.rng = np.random.default_rng(seed)
        self.t = 0
        return self._draw(), {}

    def step(self, action: int) -> tuple[dict, float, bool, bool, dict]:
        reward = float(int(action) == teacher_choice(self.obs, True))
        self.t += 1
        return self._draw(), reward, False, self.t >= 10, {}


def _model(seed: int = 0):
    from selfdisc_gym.agents.policies.slot import SlotPolicy
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([_SlotEnv, _SlotEnv])
    return PPO(SlotPolicy, venv, n_steps=16, batch_size=32, seed=seed, device="cpu"), venv


def test_demonstrations_hold_the_teachers_choices_and_cloning_learns_them() -> None:
    torch.set_num_threads(1)
    model, venv = _model()
    demos = record_demonstrations(venv, 400)
    assert demos["actions"].shape == (200, 2) and demos["obs"]["objects"].shape == (200, 2, K, 8)
    assert demos["accepted"].shape == (200, 2, K + 1)
    assert (demos["accepted"].sum(axis=2) > 1).mean() > 0.3  # ties the student cannot break by slot
    chosen = np.take_along_axis(demos["accepted"], demos["actions"][..., None], axis=2)
    assert chosen.all()  # the teacher's own choice is always among the options
    assert demos["dones"].sum() == 2 * (200 // 10)
    before = clone(model, demos, epochs=1, lr=1e-3, seed=0)
    after = clone(model, demos, epochs=40, lr=1e-3, seed=0)
    assert after["actor_loss"] < 0.5 * before["actor_loss"]
    assert after["agreement"] >= 0.9, after
    assert after["value_loss"] < before["value_loss"]


def test_cloning_is_reproducible_for_a_seed() -> None:
    torch.set_num_threads(1)
    weights = []
    for _ in range(2):
        model, venv = _model(seed=5)
        clone(model, record_demonstrations(venv, 64), epochs=3, lr=1e-3, seed=5)
        weights.append(torch.cat([p.detach().flatten() for p in model.policy.parameters()]))
    assert torch.equal(weights[0], weights[1])


def test_cloning_rejects_bad_epochs_and_learning_rate() -> None:
    model, venv = _model()
    demos = record_demonstrations(venv, 4)
    with pytest.raises(ValueError, match="imitate_epochs"):
        clone(model, demos, epochs=0, lr=1e-3, seed=0)
    with pytest.raises(ValueError, match="imitate_lr"):
        clone(model, demos, epochs=1, lr=float("nan"), seed=0)
    with pytest.raises(ValueError, match="imitate_decisions"):
        record_demonstrations(venv, 0)


def test_demonstrations_need_the_swept_flag_the_rule_reads() -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv

    class _NoSwept(_SlotEnv):
        def __init__(self) -> None:
            super().__init__()
            full = self.observation_space
            assert isinstance(full, spaces.Dict)
            self.observation_space = spaces.Dict({k: v for k, v in full.spaces.items() if k != "swept"})

        def _draw(self) -> dict[str, np.ndarray]:
            obs = super()._draw()
            del obs["swept"]
            return obs

    with pytest.raises(ValueError, match="'swept'"):
        record_demonstrations(DummyVecEnv([_NoSwept]), 4)


def test_settings_need_the_slot_scorer_and_check_the_cloning_numbers() -> None:
    assert imitation(TrainSettings()) is None
    assert imitation(TrainSettings(policy_net="slot", imitate="systematic")) == "systematic"
    with pytest.raises(ValueError, match="--policy-net slot"):
        imitation(TrainSettings(imitate="systematic"))
    with pytest.raises(ValueError, match="one of"):
        imitation(TrainSettings(policy_net="slot", imitate="oracle"))
    for field, value, option in (
        ("imitate_decisions", 0, "--imitate-decisions"),
        ("imitate_epochs", 1.5, "--imitate-epochs"),
        ("imitate_lr", -1.0, "--imitate-lr"),
    ):
        with pytest.raises(ValueError, match=option):
            checks.train_settings(TrainSettings(**{field: value}), scenes=False)


@pytest.mark.slow
def test_selfdisc_train_clones_systematic_on_the_real_env_and_evaluates_the_clone_first(tmp_path) -> None:
    """`selfdisc train --imitate systematic` on SelfDiscover-v0 (two workers, proc-train scenes): the
    demonstrations are recorded, the clone is evaluated before the first PPO update, and the summary
    records the cloning."""
    import json

    from selfdisc_gym.agents.cli import main

    out = tmp_path / "bc"
    args = ["train", "--policy-net", "slot", "--imitate", "systematic", "--imitate-decisions", "8"]
    args += ["--imitate-epochs", "2", "--timesteps", "16", "--out", str(out), "--episode-steps", "200"]
    args += ["--eval-scenes", "proc-val-0", "--eval-steps", "40", "--eval-freq", "16", "--no-progress"]
    args += ["--hp", "n_steps=8", "--hp", "batch_size=8", "--hp", "n_epochs=1"]
    assert main(args) == 0
    cloned = json.loads((out / "imitation.json").read_text())
    assert cloned["decisions"] == 8 and cloned["teacher"] == "systematic"
    assert 0.0 <= cloned["agreement"] <= 1.0 and np.isfinite(cloned["actor_loss"])
    history = json.loads((out / "eval" / "evaluations.json").read_text())
    assert [h["summary"]["timesteps"] for h in history] == [0, 16]
    assert json.loads((out / "train.json").read_text())["imitation"] == cloned
