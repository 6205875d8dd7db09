"""The training environments: the perception-wrapped SelfDiscover factory and the policy's wrapper stack.

Pipeline, inside each `SubprocVecEnv` worker (the env is built in the worker, never captured)::

    gym.make("selfdisc_gym:SelfDiscover-v0", depth=True) -> FrameLimit(episode_steps frames)
      -> SceneSampler (a training scene per episode) -> SelfPerception (config with the reward terms)
      -> DiscoveryLog (ground-truth discovery into info, for logs only)
      -> ControllerAction (one whole decision per step: a reach option (default), or a joint or hand
         action held for action_repeat frames; policies/actions.py)
      -> PolicyObservation -> Monitor
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import EnvSpec
from gymnasium.wrappers import TimeLimit
from selfdisc_gym.agents.policies.actions import make_controller
from selfdisc_gym.agents.policies.controllers import (
    Controller,
    Driver,
    PushMemory,
    object_slots,
    perception_ids,
    remembering_space,
)
from selfdisc_gym.agents.policies.observation import POLICY_KEYS, PolicyObservation
from selfdisc_gym.agents.training.discovery import DiscoveryLog
from selfdisc_gym.agents.training.scenes import SceneSampler
from selfdisc_gym.wrappers.reward import PushNovelty
from selfdisc_gym.wrappers.wrapper import OBJECT_COLUMNS

#: Info keys whose per-frame values are summed over a decision's frames (the reward's parts).
SUMMED_INFO_KEYS = ("intrinsic_reward",)
#: Info keys holding a dict of per-frame reward terms, summed term by term.
SUMMED_TERM_KEYS = ("intrinsic_terms", "reward_terms")
#: P(usable)'s column in SelfPerception's object rows.
P_USABLE_COLUMN = OBJECT_COLUMNS.index("p_usable")


class RewardParts:
    """Sums the reward and its parts in ``info`` over a decision's frames."""

    def __init__(self) -> None:
        self.total = 0.0
        self.sums: dict[str, float] = {}
        self.terms: dict[str, dict[str, float]] = {}

    def add(self, reward: SupportsFloat, info: dict) -> None:
        self.total += float(reward)
        for key in SUMMED_INFO_KEYS:
            if key in info:
                self.sums[key] = self.sums.get(key, 0.0) + float(info[key])
        for key in SUMMED_TERM_KEYS:
            if isinstance(info.get(key), dict):
                acc = self.terms.setdefault(key, {})
                for name, value in info[key].items():
                    acc[name] = acc.get(name, 0.0) + float(value)

    def info(self, last: dict) -> dict:
        """The last frame's info with the summed parts in place of its own."""
        info = dict(last)
        info.update(self.sums)
        info.update(self.terms)
        return info


class FrameLimit(TimeLimit):
    """`TimeLimit` on the frames of an env whose steps a decision wrapper above it groups.

    It truncates exactly as `TimeLimit`, but enters the spec as one of its wrappers (with
    ``max_episode_steps``) instead of setting the spec's own ``max_episode_steps``, which counts the
    outer env's steps: ``gym.make(env.spec)`` then rebuilds the limit on frames, where it was, and adds
    no `TimeLimit` counting decisions.
    """

    @property
    def spec(self) -> EnvSpec | None:  # type: ignore[override]
        return super(TimeLimit, self).spec  # gym.Wrapper's: this wrapper and its kwargs appended


class ControllerAction(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Make the action a decision of ``controller``; each `step` runs the whole decision, frame by frame.

    ``controller`` is a `Controller`, or the name of an action space of ``policies/actions.py``
    (``"joint"``, ``"hand"``, ``"reach"``; ``action_repeat`` frames per joint or hand decision), built by
    `make_controller` for ``env`` with its default config: by name, the recorded constructor arguments
    rebuild the same wrapper (``env.spec``).

    The returned reward and the reward parts in ``info`` (``intrinsic_reward`` and the dicts of terms)
    are summed over the decision's frames, so that logged parts still add up to the returned reward;
    ``info["option_frames"]`` says how many frames it took. An episode end inside the decision stops it.
    With ``remember_pushes`` (reach options) the observation gains ``pushed`` (K,): each slot's
    protoobject's pushes so far (`PushMemory`, by `SelfPerception.protoobject_ids`), and ``info``
    says which protoobject the decision pushed (``push_target``, -1 for an empty slot or a sweep).
    With ``novelty_weight`` w > 0 (it needs ``remember_pushes``) each decision also earns
    w * ``push_novelty`` (``wrappers/reward.py``: 1 / sqrt(1 + earlier pushes of the target's id), 0 for
    a target already believed usable),
    added to the reward, to ``info["intrinsic_reward"]`` and to ``info["reward_terms"]``.
    """

    def __init__(
        self,
        env: gym.Env,
        controller: Controller | str,
        remember_pushes: bool = False,
        novelty_weight: float = 0.0,
        action_repeat: int = 1,
    ) -> None:
        gym.utils.RecordConstructorArgs.__init__(
            self,
            controller=controller,
            remember_pushes=remember_pushes,
            novelty_weight=novelty_weight,
            action_repeat=action_repeat,
        )
        super().__init__(env)
        if isinstance(controller, str):
            controller = make_controller(controller, env, action_repeat)
        novelty_weight = float(novelty_weight)
        if not np.isfinite(novelty_weight) or novelty_weight < 0:
            raise ValueError(f"ControllerAction: novelty_weight must be a finite number >= 0, got {novelty_weight}")
        if novelty_weight > 0 and not remember_pushes:
            raise ValueError("ControllerAction: push novelty (novelty_weight > 0) needs remember_pushes=True")
        self.novelty_weight = novelty_weight
        self.novelty = PushNovelty()
        space = env.observation_space
        memory, ids = None, None
        if remember_pushes:
            if not isinstance(space, spaces.Dict) or "objects" not in space.spaces:
                raise ValueError("ControllerAction: remembering pushes needs SelfPerception's 'objects'")
            memory, ids = PushMemory(), perception_ids(env)
            self.observation_space = remembering_space(space, object_slots(space))
        self.driver = Driver(controller, memory, ids)
        self.action_space = controller.decision_space
        self._obs: dict[str, Any] | None = None

    @property
    def controller(self) -> Controller:
        return self.driver.controller

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self.driver.reset(seed)
        self.novelty.reset()
        self._obs = obs
        return self.driver.observe(obs), info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        if self._obs is None:
            raise ValueError("ControllerAction: step() before reset()")
        obs = self._obs
        target, usable = -1, False
        started = self.driver.begin(action, obs)
        if self.driver.ids is not None:
            ids = np.asarray(self.driver.ids())
            if isinstance(started, (int, np.integer)) and 0 <= int(started) < len(ids):
                target = int(ids[int(started)])
                usable = bool(np.asarray(obs["objects"])[int(started), P_USABLE_COLUMN] > 0.5)
        parts, frames = RewardParts(), 0
        while True:
            obs, reward, terminated, truncated, info = self.env.step(self.driver.act(obs))
            frames += 1
            parts.add(reward, info)
            if terminated or truncated or self.driver.done:
                break
        self._obs = obs
        info = parts.info(info)
        info["option_frames"] = frames
        total = parts.total
        if self.driver.ids is not None:
            info["push_target"] = target
            novelty = self.novelty(target, usable)
            terms = dict(info.get("reward_terms") or {})
            terms["push_novelty"] = novelty
            info["reward_terms"] = terms
            if self.novelty_weight > 0:
                total += self.novelty_weight * novelty
                info["intrinsic_reward"] = float(info.get("intrinsic_reward", 0.0)) + self.novelty_weight * novelty
        return self.driver.observe(obs), total, terminated, truncated, info


def controlled(env: gym.Env, action: str = "reach", action_repeat: int = 1, novelty_weight: float = 0.0) -> gym.Env:
    """``env`` with `ControllerAction` for ``action`` (default controller config); reach options remember
    their pushes (and pay ``novelty_weight`` * push novelty). A plain function of the env and keywords,
    so that an rl-zoo3 ``env_wrapper`` list can name it."""
    reach = action == "reach"
    return ControllerAction(
        env, action, remember_pushes=reach, novelty_weight=novelty_weight if reach else 0.0, action_repeat=action_repeat
    )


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
            max_episode_steps=-1,  # no registered limit: FrameLimit's
            **{"depth": True, **dict(self.env_kwargs)},  # the depth image, as the evaluation's env has it
        )
        env = SceneSampler(FrameLimit(env, self.episode_steps), self.scenes)
        return SelfPerception(env, config=self.perception, intrinsic_weight=self.intrinsic_weight)


def policy_env(
    base: gym.Env,
    action: str = "joint",
    keys: Sequence[str] = POLICY_KEYS,
    action_repeat: int = 1,
    novelty_weight: float = 0.0,
) -> gym.Env:
    """Stack the logging, the action space and the policy's observation on a perception-wrapped env."""
    return PolicyObservation(controlled(DiscoveryLog(base), action, action_repeat, novelty_weight), keys=tuple(keys))


def _worker_env(
    factory: Callable[[], gym.Env],
    action_repeat: int = 1,
    action: str = "joint",
    monitor: bool = True,
    keys: Sequence[str] = POLICY_KEYS,
    novelty_weight: float = 0.0,
) -> gym.Env:
    """Worker entry point: limit native threads, build the env, add SB3's Monitor."""
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:  # pragma: no cover - opencv is a dependency
        pass
    env = policy_env(factory(), action, keys, action_repeat, novelty_weight)
    if monitor:
        from stable_baselines3.common.monitor import Monitor

        env = Monitor(env)
    return env


def make_vec_env(
    factory: Callable[[], gym.Env],
    n_envs: int,
    action_repeat: int = 1,
    action: str = "joint",
    keys: Sequence[str] = POLICY_KEYS,
    novelty_weight: float = 0.0,
) -> Any:
    """`SubprocVecEnv` of ``n_envs`` workers (forkserver; a worker's error raised with its own cause,
    ``training/workers.py``), or an in-process `DummyVecEnv` for one."""
    from selfdisc_gym.agents.training.workers import ReportingSubprocVecEnv
    from stable_baselines3.common.vec_env import DummyVecEnv

    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    fns: list[Callable[[], gym.Env]] = [
        functools.partial(_worker_env, factory, action_repeat, action, keys=tuple(keys), novelty_weight=novelty_weight)
        for _ in range(n_envs)
    ]
    return DummyVecEnv(fns) if n_envs == 1 else ReportingSubprocVecEnv(fns)


def policy_env_from(
    factory: Callable[[], gym.Env],
    action: str = "joint",
    keys: Sequence[str] = POLICY_KEYS,
    novelty_weight: float = 0.0,
) -> gym.Env:
    """The training-time evaluation env: ``factory()`` with `DiscoveryLog`, the action space (one frame per
    joint or hand decision: the evaluated policy holds its decisions itself) and `PolicyObservation`."""
    return policy_env(factory(), action, keys, novelty_weight=novelty_weight)
