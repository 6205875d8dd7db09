"""Prediction-error curiosity: random network distillation (RND, Burda et al. 2019) on the policy's observation.

The comparison family for the belief-based reward of ``wrappers/reward.py``: instead of paying for what
the perception has come to know, RND pays for observations a network cannot predict yet. A fixed,
randomly initialised target network f and a trained predictor g see the same input the policy sees
(the `PolicyObservation` keys, flattened in sorted key order, ``x``), normalised by running statistics:

    z   = clip((x - mu) / sigma, -5, 5)                  mu, sigma: running mean and std of x
    e   = mean_i (g(z)_i - f(z)_i)^2                      the prediction error of one decision's outcome
    r   = e / sigma_e                                     sigma_e: running std of e (scale-free reward)

After every vectorised step the predictor takes one Adam step on that step's observations (all workers),
so an observation seen often stops paying. Everything (the networks' initial weights, the running
statistics, the optimizer) follows from ``seed``: the same seed gives the same rewards bit for bit on
the same observations.

`RNDReward` is a `VecEnvWrapper` in the learner's process (``selfdisc train --reward rnd``): it adds
``weight * r`` to the rewards (the perception's terms are all off then), and reports ``r`` as
``info["intrinsic_reward"]`` and the raw ``e`` as ``info["reward_terms"]["rnd"]`` so the training logs
read it like the belief reward.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from gymnasium import spaces
from stable_baselines3.common.running_mean_std import RunningMeanStd
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper
from torch import nn

#: Widths of the target and predictor networks and of the embedding they both output.
HIDDEN = 128
EMBED = 64
#: The predictor's learning rate (Adam) and the clip of the normalised input.
LEARNING_RATE = 1e-3
OBS_CLIP = 5.0


def flat_size(space: spaces.Space) -> int:
    """The length of a flattened observation of ``space`` (a Dict of Boxes, or a Box)."""
    if isinstance(space, spaces.Dict):
        return sum(flat_size(space.spaces[key]) for key in sorted(space.spaces))
    if isinstance(space, spaces.Box):
        return int(np.prod(space.shape))
    raise ValueError(f"RND: the observation must be a Dict of Boxes or a Box, got {type(space).__name__}")


def flatten(obs: Any, n: int) -> np.ndarray:
    """(n, d) float32: a batch of observations (a dict of (n, ...) arrays in sorted key order, or an array)."""
    if isinstance(obs, dict):
        return np.concatenate([np.asarray(obs[key], np.float32).reshape(n, -1) for key in sorted(obs)], axis=1)
    return np.asarray(obs, np.float32).reshape(n, -1)


class RND:
    """The target and predictor networks, their running statistics and the predictor's optimizer.

    Args:
        dim: the flattened observation's length.
        seed: seeds the networks' initial weights (the global torch generator is left as it was).
    """

    def __init__(self, dim: int, seed: int = 0, learning_rate: float = LEARNING_RATE) -> None:
        if dim < 1:
            raise ValueError(f"RND: dim must be >= 1, got {dim}")
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(int(seed))
            self.target = nn.Sequential(nn.Linear(dim, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, EMBED))
            self.predictor = nn.Sequential(
                nn.Linear(dim, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, EMBED)
            )
        for p in self.target.parameters():
            p.requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.predictor.parameters(), lr=learning_rate)
        self.obs_stats = RunningMeanStd(shape=(dim,))
        self.error_stats = RunningMeanStd(shape=())
        self.dim = dim

    def _normalise(self, x: np.ndarray) -> torch.Tensor:
        z = (x - self.obs_stats.mean) / np.sqrt(self.obs_stats.var + 1e-8)
        return torch.as_tensor(np.clip(z, -OBS_CLIP, OBS_CLIP), dtype=torch.float32)

    def errors(self, x: np.ndarray) -> np.ndarray:
        """(n,) the prediction errors e of a batch (n, dim), without learning."""
        with torch.no_grad():
            z = self._normalise(x)
            return ((self.predictor(z) - self.target(z)) ** 2).mean(dim=1).numpy().astype(np.float64)

    def step(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Score a batch (n, dim), then learn from it: returns (the raw errors e, the rewards e / sigma_e)."""
        x = np.asarray(x, np.float64)
        if x.ndim != 2 or x.shape[1] != self.dim:
            raise ValueError(f"RND: observations must be (n, {self.dim}), got shape {x.shape}")
        self.obs_stats.update(x)
        errors = self.errors(x)
        self.error_stats.update(errors)
        rewards = errors / np.sqrt(self.error_stats.var + 1e-8)
        z = self._normalise(x)
        loss = ((self.predictor(z) - self.target(z)) ** 2).mean()
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        return errors, rewards


class RNDReward(VecEnvWrapper):
    """Add ``weight`` * the RND reward of each step's new observations to a VecEnv's rewards (module doc).

    The observation that scores a step is the one the step returns (for a finished episode, the next
    episode's first; the episode's last observation is in ``info["terminal_observation"]`` and is scored
    instead).
    """

    def __init__(self, venv: VecEnv, seed: int = 0, weight: float = 1.0) -> None:
        super().__init__(venv)
        weight = float(weight)
        if not np.isfinite(weight):
            raise ValueError(f"RNDReward: weight must be finite, got {weight}")
        self.weight = weight
        self.rnd = RND(flat_size(venv.observation_space), seed)

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        obs, rewards, dones, infos = self.venv.step_wait()
        n = self.num_envs
        batch = flatten(obs, n)
        for i in range(n):
            last = infos[i].get("terminal_observation") if dones[i] else None
            if last is not None:
                batch[i] = flatten(
                    {k: np.asarray(v)[None] for k, v in last.items()}
                    if isinstance(last, dict)
                    else np.asarray(last)[None],
                    1,
                )[0]
        errors, scores = self.rnd.step(batch)
        rewards = np.asarray(rewards, np.float32) + (self.weight * scores).astype(np.float32)
        for i in range(n):
            infos[i]["intrinsic_reward"] = float(scores[i])
            terms = dict(infos[i].get("reward_terms") or {})
            terms["rnd"] = float(errors[i])
            infos[i]["reward_terms"] = terms
        return obs, rewards, dones, infos
