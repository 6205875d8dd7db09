"""One controller interface: how a policy's decision becomes the env's joint velocities, frame by frame.

A policy decides now and then; a `Controller` turns its latest decision into the environment's action
(joint velocities in [-1, 1], float32 (6,)) on every frame until the decision is spent (``done``):

- ``reset(seed)``: a new episode (drop the current decision; reseed the controller's own generator);
- ``start(decision, obs)``: validate a decision of ``decision_space`` and begin it; returns the
  validated decision (e.g. the option's index);
- ``act(obs)``: this frame's joint velocities, from the observation (``obs["joint_pos"]``);
- ``done``: the decision is spent, the policy decides again.

Implementations: `HeldAction` (one action held for ``repeat`` frames), `hand.HandTarget` (a hand
target held for ``repeat`` frames) and `reach.ReachOptions` (reach-and-push or sweep options, each
lasting until its plan ends). The same controller and the same `Driver` run in training (the
wrapper ``training/envs.py`` plays one whole decision per ``step``) and in evaluation (`DrivenPolicy`
decides whenever the controller is done and acts every frame), so the evaluation replays what was
trained.

The controllers read the robot through the env's documented API: its control period ``dt`` and its
camera model ``camera_model`` (``selfdisc_gym/env.py``) and the perception's ``protoobject_ids``
(``wrappers/wrapper.py``), reached through any wrappers with ``env.get_wrapper_attr``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, Protocol, runtime_checkable

import gymnasium as gym
import numpy as np
from gymnasium import spaces

#: The observation key a driver with a `PushMemory` adds: each slot's protoobject's pushes so far.
PUSHED = "pushed"
#: PushMemory's default cap: ``pushed`` is ``min(n, PUSH_CAP) / PUSH_CAP``.
PUSH_CAP = 3
#: The key it adds beside ``pushed``: (1,) float32, 1 when the last decision was the sweep (or there
#: was none yet this episode), else 0.
SWEPT = "swept"


def remembering_space(space: spaces.Dict, n_slots: int) -> spaces.Dict:
    """``space`` with the keys a driver with a `PushMemory` adds (``pushed`` (K,), ``swept`` (1,))."""
    return spaces.Dict(
        {
            **space.spaces,
            PUSHED: spaces.Box(0.0, 1.0, (n_slots,), np.float32),
            SWEPT: spaces.Box(0.0, 1.0, (1,), np.float32),
        }
    )


@runtime_checkable
class Controller(Protocol):
    """Turns a policy's decisions into joint velocities frame by frame (see the module docstring)."""

    @property
    def decision_space(self) -> spaces.Space:
        """The space of the policy's decisions (the training env's action space)."""
        ...

    @property
    def done(self) -> bool:
        """The current decision is spent (or none was started): the policy decides again."""
        ...

    def reset(self, seed: int | None = None) -> None: ...

    def start(self, decision: Any, obs: Mapping[str, Any]) -> Any: ...

    def act(self, obs: Mapping[str, Any]) -> np.ndarray: ...


def control_period(env: gym.Env) -> float:
    """The env's control period in seconds (SelfDiscover-v0's ``dt``), through its wrappers."""
    try:
        dt = float(env.get_wrapper_attr("dt"))
    except AttributeError as error:
        raise ValueError(
            f"controllers need the env's control period: {type(env.unwrapped).__name__} has no "
            "'dt' (SelfDiscover-v0's control period in seconds)"
        ) from error
    if not dt > 0:
        raise ValueError(f"the env's control period dt must be > 0 s, got {dt}")
    return dt


def camera_model(env: gym.Env) -> Any:
    """The robot's own camera model (SelfDiscover-v0's ``camera_model``: ``project`` and ``unproject``)."""
    try:
        camera = env.get_wrapper_attr("camera_model")
    except AttributeError as error:
        raise ValueError(
            "reach options need the robot's camera model: env.camera_model (SelfDiscover-v0); "
            f"{type(env.unwrapped).__name__} has none"
        ) from error
    if not hasattr(camera, "unproject"):
        raise ValueError(f"the env's camera_model must have unproject(uv, z), got {type(camera).__name__}")
    return camera


def perception_ids(env: gym.Env) -> Callable[[], np.ndarray]:
    """A function returning the working memory's protoobject ids of the `SelfPerception` inside ``env``."""
    try:
        env.get_wrapper_attr("protoobject_ids")
    except AttributeError as error:
        raise ValueError(
            "reach options remember their pushes by protoobject id: the env must be wrapped in "
            "SelfPerception (its protoobject_ids)"
        ) from error
    return lambda: np.asarray(env.get_wrapper_attr("protoobject_ids"))


def object_slots(space: spaces.Space) -> int:
    """K, the rows of `SelfPerception`'s object table ``objects`` (K, 8) in an observation space."""
    objects = space.spaces.get("objects") if isinstance(space, spaces.Dict) else None
    shape = None if objects is None else objects.shape
    if not shape:
        raise ValueError("the observation must be SelfPerception's Dict with an 'objects' table (K, 8)")
    return int(shape[0])


class HeldAction:
    """Hold one action of ``space`` (as float32) for ``repeat`` frames: a policy deciding at 1/repeat the rate.

    ``act`` returns the held action itself: joint velocities for a policy on the env's own actions, or a
    raw decision passed on to an env that carries its own controller (the training-time evaluation).

    A velocity command held for k frames moves the arm k times as far per decision as one frame, so a
    learning agent's early, random actions sweep the table instead of jittering in place, and the credit
    for a push lands fewer decisions after its cause.

    Raises:
        ValueError: ``repeat`` is not a positive integer, or a decision has the wrong shape.
    """

    def __init__(self, space: spaces.Space, repeat: int = 1) -> None:
        if not isinstance(repeat, int) or repeat < 1:
            raise ValueError(f"HeldAction: repeat must be a positive integer, got {repeat!r}")
        self.space = space
        self.repeat = repeat
        self._held: np.ndarray | None = None
        self._left = 0

    @property
    def decision_space(self) -> spaces.Space:
        return self.space

    @property
    def done(self) -> bool:
        return self._left == 0 or self._held is None

    def reset(self, seed: int | None = None) -> None:
        self._held, self._left = None, 0

    def start(self, decision: Any, obs: Mapping[str, Any]) -> np.ndarray:
        held = np.asarray(decision, dtype=np.float32)
        if self.space.shape is None or held.size != int(np.prod(self.space.shape)):
            raise ValueError(f"held action must have shape {self.space.shape}, got shape {held.shape}")
        self._held = held.reshape(self.space.shape)
        self._left = self.repeat
        return self._held

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        if self._held is None:
            raise ValueError("HeldAction: act() before start()")
        self._left = max(0, self._left - 1)
        return self._held.copy()


class PushMemory:
    """Which protoobjects this episode's decisions have pushed, by the perception's own protoobject ids.

    The beliefs alone do not tell an agent what it has tried: Eq. 5's touch cue is global, so every
    still protoobject loses P(usable) while the hand pushes another one, and an object never touched
    looks like one that was pushed and did not move. The memory gives each slot the number of pushes
    its protoobject has had, as ``min(n, cap) / cap`` in [0, 1] (``features``); ids come from
    `SelfPerception.protoobject_ids` (kept through occlusions by re-identification). It also remembers
    whether the last decision was the sweep (``swept``: an option past the K slots; True before the
    first decision), which `systematic`'s rule reads ("a retry waits for a sweep"), so that a policy
    that observes it can follow that rule.
    """

    def __init__(self, cap: int = PUSH_CAP) -> None:
        if cap < 1:
            raise ValueError(f"PushMemory: cap must be >= 1, got {cap}")
        self.cap = int(cap)
        self.counts: dict[int, int] = {}
        self.swept = True

    def reset(self) -> None:
        self.counts = {}
        self.swept = True

    def record(self, option: int, ids: np.ndarray) -> None:
        """Option ``option`` is about to be played: count a push of its slot's protoobject (if any), and
        remember whether it is the sweep (an option past the slots)."""
        if 0 <= option < len(ids) and ids[option] >= 0:
            key = int(ids[option])
            self.counts[key] = self.counts.get(key, 0) + 1
        self.swept = option >= len(ids)

    def features(self, ids: np.ndarray) -> np.ndarray:
        """(K,) float32 in [0, 1]: each slot's protoobject's pushes so far (0 for an empty slot)."""
        return np.array(
            [min(self.counts.get(int(i), 0), self.cap) / self.cap if i >= 0 else 0.0 for i in ids], dtype=np.float32
        )

    def observation(self, ids: np.ndarray) -> dict[str, np.ndarray]:
        """The keys of `remembering_space`: ``pushed`` (`features`) and ``swept``."""
        return {PUSHED: self.features(ids), SWEPT: np.array([float(self.swept)], dtype=np.float32)}


class Driver:
    """Runs a `Controller`: starts a decision (recording its push), acts frame by frame, observes.

    With a ``memory`` (and the perception's ``ids`` getter) each started decision is recorded as a push
    of its slot's protoobject, and `observe` adds ``pushed`` and ``swept`` (`PushMemory.observation`) to
    the observation.
    """

    def __init__(
        self, controller: Controller, memory: PushMemory | None = None, ids: Callable[[], np.ndarray] | None = None
    ) -> None:
        if memory is not None and ids is None:
            raise ValueError("Driver: a push memory needs the perception's protoobject ids (ids=...)")
        self.controller = controller
        self.memory = memory
        self.ids = ids

    @property
    def done(self) -> bool:
        return self.controller.done

    def reset(self, seed: int | None = None) -> None:
        self.controller.reset(seed)
        if self.memory is not None:
            self.memory.reset()

    def observe(self, obs: dict[str, Any]) -> dict[str, Any]:
        """``obs``, with ``pushed`` and ``swept`` when the driver remembers pushes."""
        if self.memory is None or self.ids is None:
            return obs
        return {**obs, **self.memory.observation(self.ids())}

    def begin(self, decision: Any, obs: Mapping[str, Any]) -> Any:
        """Start ``decision``; record the push of its slot's protoobject; return the validated decision."""
        started = self.controller.start(decision, obs)
        if self.memory is not None and self.ids is not None:
            self.memory.record(started, self.ids())
        return started

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        return self.controller.act(obs)


class DrivenPolicy:
    """Evaluation side: a callable ``obs -> joint velocities`` that decides whenever the controller is done.

    Subclasses give `decide(obs) -> decision` (``obs`` as the `Driver` observes it); `reset(seed)` starts
    an episode (call it before the first frame of each).
    """

    def __init__(self, driver: Driver) -> None:
        self.driver = driver

    @property
    def controller(self) -> Controller:
        return self.driver.controller

    def decide(self, obs: dict[str, Any]) -> Any:
        raise NotImplementedError

    def reset(self, seed: int | None = None) -> None:
        self.driver.reset(seed)

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        if self.driver.done:
            self.driver.begin(self.decide(self.driver.observe(obs)), obs)
        return self.driver.act(obs)
