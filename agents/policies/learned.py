"""A policy saved by `selfdisc train`, loaded for the evaluation: `load_policy` and `LearnedPolicy`.

Loading a policy needs only this module and the controllers (``policies/``), never the training code.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from selfdisc_gym.agents.policies.hand import HandTargetConfig, hand_target_velocity
from selfdisc_gym.agents.policies.observation import PolicyObservation
from selfdisc_gym.agents.policies.reach import (PUSHED, PushMemory, ReachAction, ReachConfig, ReachOptions,
                                                camera_unproject, perception_ids)

def _algo_of(path: Path) -> Any:
    """PPO or SAC, from the policy class recorded in a saved SB3 model."""
    from stable_baselines3 import PPO, SAC

    with zipfile.ZipFile(path) as archive:
        data = json.loads(archive.read("data"))
    module = str(data.get("policy_class", {}).get("__module__", ""))
    return SAC if module.startswith("stable_baselines3.sac") else PPO


class LearnedPolicy:
    """A trained SB3 model as a callable on the `SelfPerception` observation (deterministic actions).

    Each decision is held for ``action_repeat`` calls, as in training (`ActionRepeat`); `reset` starts a
    fresh hold, so call it at the start of every episode. With ``hand`` (a policy trained on hand
    targets) the held target goes through `hand_target_velocity` on every call; with ``reach`` (a
    policy trained on reach options) each decision starts an option that `ReachOptions` plays frame by
    frame until it ends, as `ReachAction` did in training. Either way the output is the env's joint
    velocity action; ``observation=None`` and neither controller give the raw model output.
    """

    def __init__(self, model: Any, observation: PolicyObservation | None, action_repeat: int = 1,
                 hand: HandTargetConfig | None = None, reach: ReachOptions | None = None,
                 memory: tuple[PushMemory, Callable[[], np.ndarray]] | None = None) -> None:
        if action_repeat < 1:
            raise ValueError(f"LearnedPolicy: action_repeat must be >= 1, got {action_repeat}")
        if hand is not None and reach is not None:
            raise ValueError("LearnedPolicy: a policy acts through hand targets or reach options, not both")
        self.model = model
        self.observation = observation
        self.action_repeat = int(action_repeat)
        self.hand = hand
        self.reach = reach
        self.memory = memory  # (PushMemory, ids getter) for a policy that observes its pushes, as ReachAction
        self._held: np.ndarray | None = None
        self._left = 0

    def _decide(self, obs: dict[str, Any]) -> np.ndarray:
        if self.memory is not None:
            obs = {**obs, PUSHED: self.memory[0].features(self.memory[1]())}
        policy_obs = obs if self.observation is None else self.observation.observation(obs)
        action, _ = self.model.predict(policy_obs, deterministic=True)
        return np.asarray(action).reshape(self.model.action_space.shape)

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        if self.reach is not None:
            if self.reach.done:
                option = self.reach.start(self._decide(obs), obs)
                if self.memory is not None:
                    self.memory[0].record(option, self.memory[1]())
            return self.reach.act(obs["joint_pos"])
        if self._left == 0 or self._held is None:
            self._held = self._decide(obs).astype(np.float32)
            self._left = self.action_repeat
        self._left -= 1
        if self.hand is not None:
            return hand_target_velocity(np.asarray(obs["joint_pos"]), self._held, self.hand)
        return self._held.copy()

    def reset(self, seed: int | None = None) -> None:
        """Start a new episode: the next call decides afresh (the policy has no other memory)."""
        self._held, self._left = None, 0
        if self.reach is not None:
            self.reach.reset(seed)
        if self.memory is not None:
            self.memory[0].reset()


def load_policy(path: str | Path, env: gym.Env) -> Callable[[dict[str, Any]], np.ndarray]:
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
    # a reach policy that observes its pushes sees the observation of ReachAction (which adds them)
    remembers = PUSHED in keys
    if remembers and meta.get("action") != "reach":
        raise ValueError(f"load_policy: {path} observes {PUSHED!r} but was not trained on reach options")
    observation = PolicyObservation(ReachAction(env) if remembers else env, keys=keys)
    for key in keys:
        want, got = model.observation_space.spaces[key].shape, observation.observation_space.spaces[key].shape
        if want != got:
            raise ValueError(f"load_policy: observation key {key!r} has shape {got}, the policy expects {want}")
    hand, reach = None, None
    if meta.get("action") == "hand":
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in (meta.get("hand") or {}).items()}
        hand = HandTargetConfig(**fields)
    elif meta.get("action") == "reach":
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in (meta.get("reach") or {}).items()}
        if "objects" not in keys:
            raise ValueError(f"load_policy: {path} acts through reach options but does not observe 'objects'")
        k = observation.observation_space.spaces["objects"].shape[0]
        reach = ReachOptions(camera_unproject(env), k, ReachConfig(**fields))
    memory = (PushMemory(), perception_ids(env)) if remembers else None
    return LearnedPolicy(model, observation, int(meta.get("action_repeat", 1)), hand, reach, memory)

