"""Policies by name for ``selfdisc eval --policy`` and ``selfdisc demo``.

``make_policy(spec, env, seed)`` returns a callable ``policy(obs) -> action`` that receives the
*wrapped* observation (the perception wrapper keeps the environment's own keys, so the naive motion
reads them unchanged). ``spec`` is ``"naive"`` (the paper's preprogrammed non-goal-directed motion),
``"random"`` (uniform random actions), ``"random-reach"`` (the reach-and-push options of
``reach_action.py`` chosen at random: a learned reach policy's control), or the path of a saved Stable-Baselines3 model, which
``selfdisc_gym.agents.train.load_policy`` loads.
"""

from __future__ import annotations

import os
from typing import Any, Callable

import numpy as np

Policy = Callable[[Any], np.ndarray]

#: names accepted besides a path
BUILTIN = ("naive", "random", "random-reach")


def policy_name(spec: str) -> str:
    """The name a policy is reported under: its builtin name, or "learned" for a path."""
    return spec if spec in BUILTIN else "learned"


def make_policy(spec: str, env: Any, seed: int) -> Policy:
    """A callable ``obs -> action`` for ``spec`` (a builtin name or a model path), seeded by ``seed``."""
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"policy: expected one of {list(BUILTIN)} or the path of a saved model, got {spec!r}")
    if spec == "naive":
        from selfdisc_gym.agents.naive import NaiveMotion

        return NaiveMotion(seed=seed)
    if spec == "random":
        from selfdisc_gym.agents.naive import RandomMotion

        return RandomMotion(seed=seed)
    if spec == "random-reach":
        from selfdisc_gym.agents.reach_action import RandomReach, camera_unproject

        space = getattr(env, "observation_space", None)
        if space is None or "objects" not in getattr(space, "spaces", {}):
            raise ValueError("policy 'random-reach' needs SelfPerception's observation (an 'objects' table)")
        return RandomReach(camera_unproject(env), space.spaces["objects"].shape[0], seed=seed)
    if not os.path.exists(spec):
        raise ValueError(
            f"policy: {spec!r} is neither one of {list(BUILTIN)} nor an existing model file "
            "(expected a path to a saved Stable-Baselines3 .zip)"
        )
    from selfdisc_gym.agents.train import load_policy

    return load_policy(spec, env)
