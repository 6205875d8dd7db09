"""A policy saved by `selfdisc train`, loaded for the evaluation: `load_policy` and `LearnedPolicy`.

Loading a policy needs only the policies (the controllers of ``actions.py`` and the observation map of
``observation.py``), never the training code. The model's own record (``model.selfdisc``, written by
``training/train.py``) names its action space, how many frames each decision was held and the
controller's config; the controller is rebuilt for the env it will act in (its control period, its
camera model), so the evaluation replays what was trained.

Nothing stored in the file is executed: ``model_file.py`` reads it as JSON and tensors only and the
model's spaces are rebuilt here from the env (Stable-Baselines3's own ``load`` is never called).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from selfdisc_gym.agents.policies.actions import ACTIONS, config_from, make_controller
from selfdisc_gym.agents.policies.controllers import (
    PUSHED,
    Controller,
    DrivenPolicy,
    Driver,
    HeldAction,
    PushMemory,
    object_slots,
    perception_ids,
    remembering_space,
)
from selfdisc_gym.agents.policies.model_file import ModelFile, build_model, read_model_file
from selfdisc_gym.agents.policies.observation import POLICY_KEYS, ObservationMap


class LearnedPolicy(DrivenPolicy):
    """A trained SB3 model as a callable on the `SelfPerception` observation (deterministic actions).

    Whenever its controller is done the model decides (on ``observation(obs)``, the policy's input, and
    with ``memory`` the pushes so far); the controller turns the decision into the env's joint velocities
    every call: a `HeldAction` or `HandTarget` holds it for ``repeat`` calls, `ReachOptions` plays the
    option until it ends. `reset` starts a fresh decision, so call it at the start of every episode.

    Args:
        model: an SB3 model (``predict``, ``action_space``).
        observation: maps the perception's observation to the model's input; None: the observation is
            already the model's input (the training-time evaluation, whose env holds `PolicyObservation`).
        controller: default: the model's raw action held for one call.
        memory, ids: a `PushMemory` and the perception's protoobject ids getter, for a policy that observes
            its pushes (``pushed``).
    """

    def __init__(
        self,
        model: Any,
        observation: ObservationMap | None = None,
        controller: Controller | None = None,
        memory: PushMemory | None = None,
        ids: Any = None,
    ) -> None:
        if controller is None:
            controller = HeldAction(model.action_space, 1)
        super().__init__(Driver(controller, memory, ids))
        self.model = model
        self.observation = observation

    def decide(self, obs: dict[str, Any]) -> np.ndarray:
        policy_obs = obs if self.observation is None else self.observation.observation(obs)
        action, _ = self.model.predict(policy_obs, deterministic=True)
        return np.asarray(action).reshape(self.model.action_space.shape)


def observation_keys(file: ModelFile) -> tuple[str, ...]:
    """What the saved policy observes: its record's ``observation_keys``, or for a model saved before they
    were recorded, ``POLICY_KEYS`` (and ``pushed`` for `SlotPolicy`), as ``training/settings.py`` chose them."""
    keys = file.meta.get("observation_keys")
    if keys is None:
        slot = file.policy == ("selfdisc_gym.agents.policies.slot", "SlotPolicy")
        return POLICY_KEYS + ((PUSHED,) if slot else ())
    if not isinstance(keys, list) or not keys or not all(isinstance(k, str) for k in keys):
        raise ValueError(f"load_policy: {file.path}: observation_keys must be a list of key names, got {keys!r:.80}")
    return tuple(keys)


def load_policy(path: str | Path, env: gym.Env) -> LearnedPolicy:
    """Load a model saved by `selfdisc train` as ``callable(wrapped_obs) -> action``, running nothing from it.

    The file is read by `model_file.read_model_file` (plain JSON and tensors only); the model's spaces are
    rebuilt from ``env`` and the file's own record (its action space, frames per decision, controller
    config, observed keys), and the weights must fit them exactly.

    Args:
        path: the ``.zip`` written by `selfdisc train` (PPO or SAC, from its policy class).
        env: the `SelfPerception`-wrapped env the policy will act in (its observation space must hold the
            policy's keys, with the same shapes as in training).

    Raises:
        ValueError: the file is missing, is not an SB3 model, needs unpickling, or does not fit the env.
    """
    file = read_model_file(path)
    path = file.path
    meta = file.meta
    keys = observation_keys(file)
    action = meta.get("action") or "joint"
    if action not in ACTIONS:
        raise ValueError(f"load_policy: {path}: recorded action {action!r} is not one of {list(ACTIONS)}")
    # a reach policy that observes its pushes sees them beside the perception's keys (Driver.observe)
    remembers = PUSHED in keys
    if remembers and action != "reach":
        raise ValueError(f"load_policy: {path} observes {PUSHED!r} but was not trained on reach options")
    if action == "reach" and "objects" not in keys:
        raise ValueError(f"load_policy: {path} acts through reach options but does not observe 'objects'")
    space = env.observation_space
    if not isinstance(space, spaces.Dict):
        raise ValueError(f"load_policy: the env's observation must be a Dict, got {type(space).__name__}")
    if remembers:
        if "objects" not in space.spaces:
            raise ValueError("load_policy: a policy that observes its pushes needs SelfPerception's 'objects'")
        space = remembering_space(space, object_slots(space))
    observation = ObservationMap(space, keys=keys)
    repeat = meta.get("action_repeat", 1)
    if not isinstance(repeat, int) or isinstance(repeat, bool) or repeat < 1:
        raise ValueError(f"load_policy: {path}: action_repeat must be an integer >= 1, got {repeat!r}")
    try:
        config = config_from(action, meta.get(action))
    except (TypeError, ValueError) as error:  # a field the config does not have, or a value out of its range
        raise ValueError(
            f"load_policy: {path}: selfdisc.{action}: its controller config does not fit ({error})"
        ) from None
    controller = make_controller(action, env, repeat, config)
    model = build_model(file, observation.observation_space, controller.decision_space)
    memory, ids = (PushMemory(), perception_ids(env)) if remembers else (None, None)
    return LearnedPolicy(model, observation, controller, memory, ids)
