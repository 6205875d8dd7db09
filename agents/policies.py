"""Policies by name for ``selfdisc eval --policy`` and ``selfdisc demo``.

``make_policy(spec, env, seed)`` returns a callable ``policy(obs) -> action`` that receives the
*wrapped* observation (the perception wrapper keeps the environment's own keys, so the naive motion
reads them unchanged). ``spec`` is ``"naive"`` (the paper's preprogrammed non-goal-directed motion),
``"random"`` (uniform random actions), or the path of a saved Stable-Baselines3 model, which
``selfdisc_gym.agents.train.load_policy`` loads.
"""

from __future__ import annotations

import os
from typing import Any, Callable

import numpy as np

Policy = Callable[[Any], np.ndarray]

#: names accepted besides a path
BUILTIN = ("naive", "random")


def policy_name(spec: str) -> str:
    """The name a policy is reported under: "naive", "random", or "learned" for a path."""
    return spec if spec in BUILTIN else "learned"


def make_policy(spec: str, env: Any, seed: int) -> Policy:
    """A callable ``obs -> action`` for ``spec`` ("naive", "random" or a model path), seeded by ``seed``."""
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"policy: expected 'naive', 'random' or the path of a saved model, got {spec!r}")
    if spec == "naive":
        from selfdisc_gym.agents.naive import NaiveMotion

        return NaiveMotion(seed=seed)
    if spec == "random":
        from selfdisc_gym.agents.naive import RandomMotion

        return RandomMotion(seed=seed)
    if not os.path.exists(spec):
        raise ValueError(
            f"policy: {spec!r} is neither 'naive' nor 'random' nor an existing model file "
            "(expected a path to a saved Stable-Baselines3 .zip)"
        )
    from selfdisc_gym.agents.train import load_policy

    return load_policy(spec, env)
