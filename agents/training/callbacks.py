"""Stable-Baselines3 callbacks of `selfdisc train`: reward parts in TensorBoard, discovery on held-out seeds.

- `RewardPartsCallback` logs, separately, the intrinsic part of the reward (``info["intrinsic_reward"]``,
  from the perception's beliefs only), the extrinsic part (the environment's own reward, zero for
  ``SelfDiscover-v0``), each intrinsic term when the wrapper reports them, and at every episode end the
  discovery rate and false discoveries scored by `DiscoveryLog` against ground truth. Ground truth is read
  here for logging only; it never reaches the reward or the observation.
- `DiscoveryEvalCallback` runs the current policy deterministically on held-out (scene, seed) pairs every
  ``eval_freq`` environment steps, logs ``eval/*``, appends to ``evaluations.json`` and keeps the best
  model (most discoveries net of false ones, then fewest median steps to all).
- `AtomicCheckpointCallback` is SB3's `CheckpointCallback` with each checkpoint written atomically
  (``agents/storage.py``): an interrupted save never leaves a truncated ``.zip``.

Every file these callbacks write (``evaluations.json``, ``best_model.zip``, checkpoints) is written
atomically.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, cast

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.policies.controllers import HeldAction
from selfdisc_gym.agents.policies.learned import LearnedPolicy
from selfdisc_gym.agents.storage import save_model, write_json
from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback

#: Info key under which the perception wrapper may report its intrinsic reward terms (a dict name -> value).
REWARD_TERMS_KEYS = ("intrinsic_terms", "reward_terms")


def _reward_terms(info: dict) -> dict[str, float]:
    """The intrinsic reward's terms from one step's info, {} when the wrapper does not report them."""
    for key in REWARD_TERMS_KEYS:
        terms = info.get(key)
        if isinstance(terms, dict):
            return {str(k): float(cast(Any, v)) for k, v in terms.items() if np.isscalar(v)}
    return {}


class RewardPartsCallback(BaseCallback):
    """Log intrinsic and extrinsic reward, the intrinsic terms, and the episodes' discovery separately.

    Args:
        intrinsic_weight: the ``intrinsic_weight`` of `SelfPerception`, so that the extrinsic part is
            ``reward - intrinsic_weight * info["intrinsic_reward"]``.
    """

    def __init__(self, intrinsic_weight: float = 1.0, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.intrinsic_weight = float(intrinsic_weight)
        self._ep_intrinsic: np.ndarray | None = None
        self._ep_extrinsic: np.ndarray | None = None
        #: every finished episode's discovery summary, in order (also read by tests)
        self.episodes: list[dict[str, Any]] = []
        self.intrinsic_sum = 0.0
        self.intrinsic_abs_sum = 0.0
        self.steps = 0

    def _on_training_start(self) -> None:
        n = self.training_env.num_envs
        self._ep_intrinsic = np.zeros(n)
        self._ep_extrinsic = np.zeros(n)

    def _on_step(self) -> bool:
        infos: Sequence[dict] = self.locals["infos"]
        # VecEnvs return float32 rewards: subtract in float32 so that a zero extrinsic part reads exactly 0
        rewards = np.asarray(self.locals["rewards"], dtype=np.float32).reshape(-1)
        dones = np.asarray(self.locals["dones"]).reshape(-1)
        assert self._ep_intrinsic is not None and self._ep_extrinsic is not None
        for i, info in enumerate(infos):
            intrinsic = float(info.get("intrinsic_reward", 0.0))
            extrinsic = float(rewards[i] - np.float32(self.intrinsic_weight * intrinsic))
            self.intrinsic_sum += intrinsic
            self.intrinsic_abs_sum += abs(intrinsic)
            self.steps += 1
            self._ep_intrinsic[i] += intrinsic
            self._ep_extrinsic[i] += extrinsic
            self.logger.record_mean("reward/intrinsic_step", intrinsic)
            self.logger.record_mean("reward/extrinsic_step", extrinsic)
            for name, value in _reward_terms(info).items():
                self.logger.record_mean(f"reward_terms/{name}", value)
            if dones[i]:
                self.logger.record_mean("reward/intrinsic_episode", float(self._ep_intrinsic[i]))
                self.logger.record_mean("reward/extrinsic_episode", float(self._ep_extrinsic[i]))
                self._ep_intrinsic[i] = self._ep_extrinsic[i] = 0.0
                found = info.get("discovery")
                if found is not None:
                    self.episodes.append(dict(found))
                    self.logger.record_mean("discovery/rate", float(found["rate"]))
                    self.logger.record_mean("discovery/false", float(found["false"]))
                    if found["steps_to_all"] is not None:
                        self.logger.record_mean("discovery/steps_to_all", float(found["steps_to_all"]))
        return True


def summarize(runs: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """Pool episode summaries: discovered, total, rate, false, median_steps_to_all (None if under half finish).

    An episode that never discovers every usable object counts as infinitely long for the median.
    """
    discovered = sum(int(r["discovered"]) for r in runs)
    total = sum(int(r["total"]) for r in runs)
    steps = [math.inf if r["steps_to_all"] is None else float(r["steps_to_all"]) for r in runs]
    median = float(np.median(steps)) if steps else math.inf
    return {
        "discovered": discovered,
        "total": total,
        "rate": discovered / total if total else 1.0,
        "false": sum(int(r["false"]) for r in runs),
        "median_steps_to_all": None if math.isinf(median) else median,
        "episodes": len(runs),
    }


def run_discovery_episodes(
    act: Callable[[Any], np.ndarray],  # the policy; its reset() is called per episode when it has one
    env: gym.Env,
    episodes: Sequence[tuple[str, int]],
    max_steps: int,
    stop_when_all: bool = True,
) -> list[dict[str, Any]]:
    """Run ``act`` for at most ``max_steps`` in each (scene, seed); return each episode's discovery summary.

    ``env`` must carry `DiscoveryLog` (``info["discovery"]``). With ``stop_when_all`` an episode stops
    once every usable object is discovered (saves time during training; false discoveries after that
    point are then not counted; the final comparison, `selfdisc eval`, always runs full episodes).
    """
    results = []
    for scene, seed in episodes:
        obs, info = env.reset(seed=int(seed), options={"scene": scene})
        if hasattr(act, "reset"):
            act.reset()
        for _ in range(max_steps):
            obs, _, terminated, truncated, info = env.step(act(obs))
            if terminated or truncated or (stop_when_all and info["discovery"]["steps_to_all"] is not None):
                break
        found = dict(info["discovery"])
        found.update(scene=scene, seed=int(seed))
        results.append(found)
    return results


class DiscoveryEvalCallback(BaseCallback):
    """Every ``eval_freq`` env steps, score discovery of the current policy on held-out (scene, seed) pairs.

    Args:
        make_env: builds the evaluation env (policy observation on top of `DiscoveryLog`), once, lazily.
        episodes: the held-out (scene, seed) pairs.
        max_steps: steps per evaluation episode.
        eval_freq: environment steps (summed over workers) between evaluations.
        out_dir: where ``evaluations.json`` and ``best_model.zip`` go.
        action_repeat: frames each action is held, as in training.
        evaluate_at_start: also evaluate before the first update (the cloned policy of ``--imitate``).
    """

    def __init__(
        self,
        make_env: Callable[[], gym.Env],
        episodes: Sequence[tuple[str, int]],
        max_steps: int,
        eval_freq: int,
        out_dir: Path,
        action_repeat: int = 1,
        verbose: int = 0,
        evaluate_at_start: bool = False,
    ) -> None:
        super().__init__(verbose)
        self.evaluate_at_start = bool(evaluate_at_start)
        if not episodes:
            raise ValueError("DiscoveryEvalCallback: episodes must hold at least one (scene, seed) pair")
        if max_steps < 1 or eval_freq < 1:
            raise ValueError(
                f"DiscoveryEvalCallback: max_steps and eval_freq must be >= 1, got {max_steps}, {eval_freq}"
            )
        self.make_env = make_env
        self.episodes = [(str(s), int(k)) for s, k in episodes]
        self.max_steps = int(max_steps)
        self.eval_freq = int(eval_freq)
        self.out_dir = Path(out_dir)
        self.action_repeat = int(action_repeat)
        self.env: gym.Env | None = None
        self.history: list[dict[str, Any]] = []
        self._last_eval = 0
        self._best: tuple[float, float] | None = None

    def evaluate(self) -> dict[str, Any]:
        """Run the held-out episodes now; log, record and return the pooled summary."""
        if self.env is None:
            self.env = self.make_env()

        # the evaluation env already gives the policy's observation; hold actions as in training
        policy = LearnedPolicy(self.model, None, HeldAction(self.model.action_space, self.action_repeat))
        runs = run_discovery_episodes(policy, self.env, self.episodes, self.max_steps)
        summary = summarize(runs)
        summary["timesteps"] = int(self.num_timesteps)
        self.logger.record("eval/discovery_rate", summary["rate"])
        self.logger.record("eval/false_discoveries", summary["false"])
        median = summary["median_steps_to_all"]
        self.logger.record("eval/median_steps_to_all", float(self.max_steps + 1 if median is None else median))
        self.history.append({"summary": summary, "runs": runs})
        self.out_dir.mkdir(parents=True, exist_ok=True)
        write_json(self.out_dir / "evaluations.json", self.history, allow_nan=True)
        score = (summary["discovered"] - summary["false"], -(self.max_steps + 1 if median is None else median))
        if self._best is None or score > self._best:
            self._best = score
            save_model(self.model, self.out_dir / "best_model.zip")
        return summary

    def _on_training_start(self) -> None:
        self._last_eval = int(self.model.num_timesteps)  # a resumed run counts from its checkpoint
        if self.evaluate_at_start:
            self.evaluate()
            self.logger.dump(self.num_timesteps)

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last_eval >= self.eval_freq:
            self._last_eval = self.num_timesteps
            self.evaluate()
            self.logger.dump(self.num_timesteps)
        return True

    def _on_training_end(self) -> None:
        if self.num_timesteps != self._last_eval:
            self._last_eval = self.num_timesteps
            self.evaluate()
            self.logger.dump(self.num_timesteps)
        if self.env is not None:
            self.env.close()
            self.env = None


class AtomicCheckpointCallback(CheckpointCallback):
    """SB3's `CheckpointCallback` (same arguments, same file names) writing each model checkpoint atomically.

    Only the model is checkpointed (``save_replay_buffer`` and ``save_vecnormalize`` are refused: this
    project uses neither).
    """

    def __init__(self, save_freq: int, save_path: str, name_prefix: str = "rl_model", verbose: int = 0) -> None:
        if save_freq < 1:
            raise ValueError(f"checkpoint frequency: expected >= 1 step, got {save_freq}")
        super().__init__(save_freq, save_path, name_prefix, verbose=verbose)

    def _on_step(self) -> bool:
        if self.n_calls % self.save_freq == 0:
            path = self._checkpoint_path(extension="zip")
            save_model(self.model, path)
            if self.verbose >= 2:
                print(f"Saving model checkpoint to {path}")
        return True
