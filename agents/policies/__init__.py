"""Policies by name for ``selfdisc eval --policy`` and ``selfdisc demo``.

``make_policy(spec, env, seed)`` returns a callable ``policy(obs) -> action`` that receives the
*wrapped* observation (the perception wrapper keeps the environment's own keys, so the naive motion
reads them unchanged). ``spec`` is ``"naive"`` (the paper's preprogrammed non-goal-directed motion,
``naive.py``), ``"random"`` (uniform random actions), ``"random-reach"`` (the reach-and-push options of
``reach.py`` chosen at random: a learned reach policy's control), ``"systematic"`` (the same options by a
scripted rule: push every attended protoobject not yet pushed, then sweep; ``systematic.py``), ``"curious"``
(the same candidates, pushed in the order of their expected information gain about usability per
expected frame under a push-outcome model learned from the perception's own readings; ``curious.py``), ``"oracle"``
(every object pushed, a movable one until it moved, read from the ground truth the evaluation hands it: ``oracle.py``, the upper
bound of exploration), the name of a shipped model
(``"ppo-reach"``, the file ``agents/models/ppo_reach_seed1.zip``: an MLP; ``"slot-clone"``,
``agents/models/slot_clone_seed0.zip``: the slot scorer cloned from ``systematic``, observing ``pushed``
and ``swept``, chosen on proc-val; each with its model card beside it; read through package resources), or the
path of a model saved by ``selfdisc train``, which ``learned.load_policy`` loads.
"""

from __future__ import annotations

import importlib.resources
import os
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np

Policy = Callable[[Any], np.ndarray]

#: names accepted besides a model
BUILTIN = ("naive", "random", "random-reach", "oracle", "systematic", "curious")
#: shipped models by name -> file in the package's ``models/`` folder
SHIPPED = {"ppo-reach": "ppo_reach_seed1.zip", "slot-clone": "slot_clone_seed0.zip"}
#: every policy name ``make_policy`` knows, builtin then shipped (the CLI's ``--policy`` help lists them)
NAMES = (*BUILTIN, *SHIPPED)
#: where the shipped model lived before 0.2.0 (still accepted, with a DeprecationWarning)
LEGACY_PATHS = {"agents/policies/ppo_reach_seed1.zip": "ppo-reach"}


def shipped_model(name: str) -> str:
    """The file of the shipped model ``name`` (a key of ``SHIPPED``), through package resources."""
    if name not in SHIPPED:
        raise ValueError(f"shipped model: expected one of {list(SHIPPED)}, got {name!r}")
    return str(importlib.resources.files("selfdisc_gym.agents") / "models" / SHIPPED[name])


def model_path(spec: str) -> str | None:
    """The model file a policy ``spec`` names (a shipped name, the legacy path or an existing file), else None."""
    if spec in SHIPPED:
        return shipped_model(spec)
    if os.path.isfile(spec):
        return spec
    legacy = LEGACY_PATHS.get(os.path.normpath(spec).replace(os.sep, "/"))
    if legacy is not None:
        warnings.warn(
            f"policy {spec!r}: the shipped model moved to agents/models/; name it {legacy!r}",
            DeprecationWarning,
            stacklevel=2,
        )
        return shipped_model(legacy)
    return None


def policy_name(spec: str) -> str:
    """The name a policy is reported under: its builtin or shipped name, or "learned" for a model file."""
    return spec if spec in BUILTIN or spec in SHIPPED else "learned"


def make_policy(spec: str, env: Any, seed: int) -> Policy:
    """A callable ``obs -> action`` for ``spec`` (a builtin name, a shipped model or a model path), seeded
    by ``seed``."""
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"policy: expected one of {list(BUILTIN)} or the path of a saved model, got {spec!r}")
    if spec == "naive":
        from selfdisc_gym.agents.policies.controllers import control_period
        from selfdisc_gym.agents.policies.naive import NaiveMotion

        return NaiveMotion(seed=seed, dt=control_period(env))
    if spec == "random":
        from selfdisc_gym.agents.policies.naive import RandomMotion

        return RandomMotion(seed=seed)
    if spec == "random-reach":
        from selfdisc_gym.agents.policies.controllers import control_period
        from selfdisc_gym.agents.policies.reach import RandomReach, camera_unproject

        space = getattr(env, "observation_space", None)
        if space is None or "objects" not in getattr(space, "spaces", {}):
            raise ValueError("policy 'random-reach' needs SelfPerception's observation (an 'objects' table)")
        return RandomReach(camera_unproject(env), space.spaces["objects"].shape[0], seed=seed, dt=control_period(env))
    if spec == "oracle":
        from selfdisc_gym.agents.policies.controllers import control_period
        from selfdisc_gym.agents.policies.oracle import OracleExplorer

        return OracleExplorer(dt=control_period(env))
    if spec == "systematic":
        from selfdisc_gym.agents.policies.controllers import control_period, object_slots, perception_ids
        from selfdisc_gym.agents.policies.reach import camera_unproject
        from selfdisc_gym.agents.policies.systematic import SystematicReach

        space = getattr(env, "observation_space", None)
        if space is None or "objects" not in getattr(space, "spaces", {}):
            raise ValueError("policy 'systematic' needs SelfPerception's observation (an 'objects' table)")
        return SystematicReach(
            camera_unproject(env), object_slots(space), perception_ids(env), seed=seed, dt=control_period(env)
        )
    if spec == "curious":
        from selfdisc_gym.agents.policies.controllers import control_period, object_slots, perception_ids
        from selfdisc_gym.agents.policies.curious import CuriousReach
        from selfdisc_gym.agents.policies.reach import camera_unproject
        from selfdisc_gym.agents.policies.slot_features import PerceptionSlots

        space = getattr(env, "observation_space", None)
        if space is None or "objects" not in getattr(space, "spaces", {}):
            raise ValueError("policy 'curious' needs SelfPerception's observation (an 'objects' table)")
        ids = perception_ids(env)
        return CuriousReach(
            camera_unproject(env),
            object_slots(space),
            ids,
            PerceptionSlots(env, ids),
            env.get_wrapper_attr("config"),
            seed=seed,
            dt=control_period(env),
        )
    path = model_path(spec)
    if path is None:
        raise ValueError(
            f"policy: {spec!r} is neither one of {list(BUILTIN) + list(SHIPPED)} nor an existing model file "
            "(expected a path to a saved Stable-Baselines3 .zip)"
        )
    from selfdisc_gym.agents.extras import require

    require("train", f"policy {spec!r} (a Stable-Baselines3 model)", ("torch", "stable_baselines3"))
    from selfdisc_gym.agents.policies.learned import load_policy

    return load_policy(path, env)
