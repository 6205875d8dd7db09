"""A policy saved by `selfdisc train`, loaded for the evaluation: `load_policy` and `LearnedPolicy`.

Loading a policy needs only the policies (the controllers of ``actions.py`` and the observation map of
``observation.py``), never the training code. The model's own record (``model.selfdisc``, written by
``training/train.py``) names its action space, how many frames each decision was held and the
controller's config; the controller is rebuilt for the env it will act in (its control period, its
camera model), so the evaluation replays what was trained.
"""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from selfdisc_gym.agents.policies.actions import config_from, make_controller
from selfdisc_gym.agents.policies.controllers import (
    PUSHED,
    Controller,
    DrivenPolicy,
    Driver,
    HeldAction,
    PushMemory,
    object_slots,
    perception_ids,
)
from selfdisc_gym.agents.policies.observation import ObservationMap


def _algo_of(path: Path) -> Any:
    """PPO or SAC, from the policy class recorded in a saved SB3 model."""
    from stable_baselines3 import PPO, SAC

    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data"))
    module = str(data.get("policy_class", {}).get("__module__", ""))
    return SAC if module.startswith("stable_baselines3.sac") else PPO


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


def load_policy(path: str | Path, env: gym.Env) -> LearnedPolicy:
    """Load a model saved by `selfdisc train` as ``callable(wrapped_obs) -> action``.

    Args:
        path: the ``.zip`` written by `selfdisc train` (PPO or SAC, detected from the file).
        env: the `SelfPerception`-wrapped env the policy will act in (its observation space must hold the
            policy's keys, with the same shapes as in training).

    Raises:
        ValueError: the file is missing or is not an SB3 model, or the env does not match the policy.
    """
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"load_policy: no model file at {path}; expected a .zip written by `selfdisc train`")
    try:
        algo = _algo_of(path)
    except (zipfile.BadZipFile, KeyError, json.JSONDecodeError) as error:
        raise ValueError(f"load_policy: {path} is not a Stable-Baselines3 model zip ({error})") from error
    model = algo.load(path, device="cpu")
    keys = tuple(model.observation_space.spaces)
    meta = getattr(model, "selfdisc", None) or {}
    action = meta.get("action") or "joint"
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
        k = object_slots(space)
        space = spaces.Dict({**space.spaces, PUSHED: spaces.Box(0.0, 1.0, (k,), np.float32)})
    observation = ObservationMap(space, keys=keys)
    for key in keys:
        want, got = model.observation_space.spaces[key].shape, observation.observation_space.spaces[key].shape
        if want != got:
            raise ValueError(f"load_policy: observation key {key!r} has shape {got}, the policy expects {want}")
    controller = make_controller(
        action,
        env,
        int(meta.get("action_repeat", 1)),
        config_from(action, meta.get(action)),
        decision_space=model.action_space,
    )
    memory, ids = (PushMemory(), perception_ids(env)) if remembers else (None, None)
    return LearnedPolicy(model, observation, controller, memory, ids)
