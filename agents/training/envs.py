"""The training environments: the perception-wrapped SelfDiscover factory and the policy's wrapper stack.

Pipeline, inside each `SubprocVecEnv` worker (the env is built in the worker, never captured)::

    gym.make("selfdisc_gym:SelfDiscover-v0", max_episode_steps=episode_steps)
      -> SceneSampler (a training scene per episode) -> SelfPerception (config with the reward terms)
      -> DiscoveryLog (ground-truth discovery into info, for logs only)
      -> ReachAction (default: the policy picks a protoobject to push or a sweep; policies/reach.py)
         | HandTargetAction + ActionRepeat (``--action hand``) | ActionRepeat (``--action joint``)
      -> PolicyObservation -> Monitor
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym

from selfdisc_gym.agents.policies.controllers import ActionRepeat
from selfdisc_gym.agents.policies.hand import HandTargetAction, HandTargetConfig
from selfdisc_gym.agents.policies.observation import POLICY_KEYS, PolicyObservation
from selfdisc_gym.agents.policies.reach import ReachAction, ReachConfig
from selfdisc_gym.agents.training.discovery import DiscoveryLog
from selfdisc_gym.agents.training.scenes import SceneSampler
from selfdisc_gym.agents.training.settings import ACTIONS

@dataclass(frozen=True)
class SelfDiscoverFactory:
    """Builds one perception-wrapped SelfDiscover env (picklable: built inside each worker)."""

    scenes: tuple[str, ...]
    episode_steps: int
    perception: Any = None  # PerceptionConfig or None (defaults)
    intrinsic_weight: float = 1.0
    env_kwargs: tuple[tuple[str, Any], ...] = ()

    def __call__(self) -> gym.Env:
        from selfdisc_gym.wrappers import SelfPerception

        env = gym.make(
            "selfdisc_gym:SelfDiscover-v0",
            scene=self.scenes[0],
            max_episode_steps=self.episode_steps,
            **dict(self.env_kwargs),
        )
        env = SceneSampler(env, self.scenes)
        return SelfPerception(env, config=self.perception, intrinsic_weight=self.intrinsic_weight)


def policy_env(base: gym.Env, action: str = "joint", keys: Sequence[str] = POLICY_KEYS) -> gym.Env:
    """Stack the logging, the action space and the policy's observation on a perception-wrapped env."""
    if action not in ACTIONS:
        raise ValueError(f"action must be one of {list(ACTIONS)}, got {action!r}")
    env: gym.Env = DiscoveryLog(base)
    if action == "hand":
        env = HandTargetAction(env, HandTargetConfig())
    elif action == "reach":
        env = ReachAction(env, ReachConfig())
    return PolicyObservation(env, keys=tuple(keys))


def _worker_env(factory: Callable[[], gym.Env], action_repeat: int = 1, action: str = "joint",
                monitor: bool = True, keys: Sequence[str] = POLICY_KEYS) -> gym.Env:
    """Worker entry point: limit native threads, build the env, hold actions, add SB3's Monitor."""
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:  # pragma: no cover - opencv is a dependency
        pass
    env = policy_env(factory(), action, keys)
    if action_repeat > 1:
        env = ActionRepeat(env, action_repeat)
    if monitor:
        from stable_baselines3.common.monitor import Monitor

        env = Monitor(env)
    return env


def make_vec_env(factory: Callable[[], gym.Env], n_envs: int, action_repeat: int = 1, action: str = "joint",
                 keys: Sequence[str] = POLICY_KEYS) -> Any:
    """`SubprocVecEnv` of ``n_envs`` workers (forkserver), or an in-process `DummyVecEnv` for one."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    fns = [functools.partial(_worker_env, factory, action_repeat, action, keys=tuple(keys)) for _ in range(n_envs)]
    return DummyVecEnv(fns) if n_envs == 1 else SubprocVecEnv(fns)


def policy_env_from(factory: Callable[[], gym.Env], action: str = "joint", keys: Sequence[str] = POLICY_KEYS) -> gym.Env:
    """The evaluation env: ``factory()`` with `DiscoveryLog`, the action space and `PolicyObservation`."""
    return policy_env(factory(), action, keys)

