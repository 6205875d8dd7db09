"""The action spaces a policy acts in, by name, each one `Controller` (``policies/controllers.py``).

- ``"joint"``: the env's joint velocities, each held for ``repeat`` frames (`HeldAction`);
- ``"hand"``: a hand target in [-1, 1]^4 held for ``repeat`` frames (`hand.HandTarget`);
- ``"reach"``: one of K + 1 reach-and-push / sweep options, each lasting until it ends
  (`reach.ReachOptions`; ``repeat`` is not used).

`make_controller` builds the controller for an env from the env's own documented API (its control
period ``dt``, its ``camera_model``, the perception's object table); `controller_config` is what a saved
model records of the controller (``selfdisc train``), so that `policies/learned.py` rebuilds the same one.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import gymnasium as gym
from gymnasium import spaces
from selfdisc_gym.agents.policies.controllers import Controller, HeldAction, control_period, object_slots
from selfdisc_gym.agents.policies.hand import HandTarget, HandTargetConfig
from selfdisc_gym.agents.policies.reach import ReachConfig, ReachOptions, camera_unproject

#: The action spaces a policy can be trained in: joint velocities, hand targets, reach options.
ACTIONS = ("joint", "hand", "reach")
#: The config dataclass of each action space's controller (None: nothing to configure).
CONFIGS: dict[str, Any] = {"joint": None, "hand": HandTargetConfig, "reach": ReachConfig}
#: Keys that older saved models recorded in a controller's config and that now come from the env.
_FROM_ENV = ("dt",)


def controller_config(action: str, config: Any = None) -> dict[str, Any] | None:
    """The JSON-ready fields of ``action``'s controller config (default config when None)."""
    _check(action)
    cls = CONFIGS[action]
    if cls is None:
        return None
    fields = dataclasses.asdict(config if config is not None else cls())
    return {k: list(v) if isinstance(v, tuple) else v for k, v in fields.items()}


def config_from(action: str, fields: Mapping[str, Any] | None) -> Any:
    """``action``'s controller config from recorded fields (lists become tuples; ``dt`` is the env's now).

    Raises:
        TypeError: a field the config does not have.
        ValueError: a field's value is not of its default's kind: true or false where the default is a
            bool, a finite number (an integer where the default is one), or as many finite numbers as the
            default holds.
    """
    _check(action)
    cls = CONFIGS[action]
    if cls is None:
        return None
    kept = {k: tuple(v) if isinstance(v, list) else v for k, v in (fields or {}).items() if k not in _FROM_ENV}
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    for name, value in kept.items():
        default = defaults.get(name)
        if default is None:
            continue  # an unknown field: the constructor's TypeError names it
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise ValueError(f"{cls.__name__}.{name} must be true or false, got {value!r:.80}")
            continue
        values = value if isinstance(value, tuple) else (value,)
        shape = len(default) if isinstance(default, tuple) else None
        ok = (shape is None) != isinstance(value, tuple) and (shape is None or len(values) == shape)
        ok = ok and all(_finite(v, integer=isinstance(default, int)) for v in values)
        if not ok:
            kind = (
                f"{shape} finite numbers"
                if shape
                else ("an integer" if isinstance(default, int) else "a finite number")
            )
            raise ValueError(f"{cls.__name__}.{name} must be {kind}, got {value!r:.80}")
    return cls(**kept)


def _finite(value: Any, integer: bool) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    return isinstance(value, int) if integer else math.isfinite(value)


def make_controller(
    action: str, env: gym.Env, repeat: int = 1, config: Any = None, decision_space: spaces.Space | None = None
) -> Controller:
    """The controller of ``action`` for ``env`` (perception-wrapped SelfDiscover for ``"reach"``).

    Args:
        action: one of ``ACTIONS``.
        env: the env the controller acts in; its ``dt`` (and for reach its ``camera_model`` and the
            object table's K) are read from it.
        repeat: frames each joint or hand decision is held.
        config: the controller's config (`HandTargetConfig`, `ReachConfig`), default when None.
        decision_space: for ``"joint"``, the space of the held action (default: the env's action space).
    """
    _check(action)
    if action == "joint":
        space = decision_space if decision_space is not None else env.action_space
        if not isinstance(space, spaces.Box):
            raise ValueError(f"joint actions must be a Box, got {space}")
        return HeldAction(space, repeat)
    dt = control_period(env)
    if action == "hand":
        return HandTarget(dt, config, repeat)
    obs_space = env.observation_space
    if not isinstance(obs_space, spaces.Dict) or not {"objects", "joint_pos", "image"} <= set(obs_space.spaces):
        raise ValueError(
            "reach options: the observation must be SelfPerception's Dict with 'objects', 'joint_pos' and 'image'"
        )
    return ReachOptions(camera_unproject(env), object_slots(obs_space), config, dt=dt)


def _check(action: str) -> None:
    if action not in ACTIONS:
        raise ValueError(f"action must be one of {list(ACTIONS)}, got {action!r}")
