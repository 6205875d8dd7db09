"""`SelfDiscoverReach-v0`: the whole training stack of `selfdisc train` as one registered env, for rl-zoo3.

rl-zoo3 (and SB3's ``make_vec_env``) wrap the env that ``gym.make`` returns in ``Monitor`` *first*, and
apply a yml's ``env_wrapper`` list on top of it. With the training stack given as an ``env_wrapper`` list,
``Monitor`` would sit under the stack's own episode limit and never see an episode end: its files stay
empty, no episode statistics are logged and an evaluation waiting for an episode end never returns.
Registered here as one env, the stack is under ``Monitor``, which then counts decisions and episodes::

    python -m rl_zoo3.train --algo ppo --gym-packages selfdisc_gym.agents.training.zoo \\
        --env SelfDiscoverReach-v0 --conf-file hyperparams/ppo.yml --vec-env subproc --seed 0

One step of `SelfDiscoverReach-v0` is one decision (``training/envs.py``'s pipeline, as `selfdisc train`
builds it in each worker): the registered ``SelfDiscover-v0`` limited to ``episode_steps`` frames, a
scene drawn per episode, `SelfPerception` with the chosen intrinsic reward terms, `DiscoveryLog`, the
decision's controller (`ControllerAction`) and `PolicyObservation`. The keywords default to
`TrainSettings`' defaults (``training/settings.py``); ``hyperparams/ppo.yml`` gives them as ``env_kwargs``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import register, registry

#: The registered id of the pre-wrapped training env.
ENV_ID = "SelfDiscoverReach-v0"
#: Its entry point (a string: registering imports nothing heavy).
ENTRY_POINT = "selfdisc_gym.agents.training.zoo:make_training_env"


def make_training_env(
    *,
    scenes: Sequence[str] | None = None,
    episode_steps: int | None = None,
    reward_terms: Sequence[str] | None | str = "default",
    action: str | None = None,
    action_repeat: int | None = None,
    intrinsic_weight: float | None = None,
    policy_net: str | None = None,
) -> gym.Env:
    """The training env of `selfdisc train` for the given settings (None: `TrainSettings`' default).

    ``reward_terms`` is a list of intrinsic terms to switch on, ``None`` for the wrapper's own switches,
    or the string ``"default"`` for `TrainSettings`' default terms.

    Raises:
        ValueError: a setting of the wrong kind (named, with the value given and what was expected).
    """
    import cv2
    from selfdisc_gym.agents.training.envs import SelfDiscoverFactory, policy_env
    from selfdisc_gym.agents.training.settings import (
        TrainSettings,
        frames_per_action,
        novelty_weight,
        perception_config,
        policy_keys,
        training_scenes,
    )

    cv2.setNumThreads(1)  # one core per worker, as selfdisc train's workers
    changes: dict[str, Any] = {}
    if scenes is not None:
        if isinstance(scenes, str) or not all(isinstance(s, str) and s for s in scenes):
            raise ValueError(f"{ENV_ID}: scenes: expected a list of scene names, got {scenes!r}")
        changes["scenes"] = tuple(scenes)
    if reward_terms != "default":
        if reward_terms is not None and (
            isinstance(reward_terms, str) or not all(isinstance(t, str) for t in reward_terms)
        ):
            raise ValueError(f"{ENV_ID}: reward_terms: expected a list of term names or None, got {reward_terms!r}")
        changes["reward_terms"] = None if reward_terms is None else tuple(reward_terms)
    for name, value, kind in (
        ("episode_steps", episode_steps, int),
        ("action_repeat", action_repeat, int),
        ("action", action, str),
        ("intrinsic_weight", intrinsic_weight, (int, float)),
        ("policy_net", policy_net, str),
    ):
        if value is None:
            continue
        if not isinstance(value, kind) or isinstance(value, bool):
            raise ValueError(f"{ENV_ID}: {name}: expected {kind}, got {value!r}")
        if name in ("episode_steps", "action_repeat") and int(value) < 1:
            raise ValueError(f"{ENV_ID}: {name}: expected a positive number of frames, got {value!r}")
        changes[name] = value
    settings = dataclasses.replace(TrainSettings(), **changes)
    factory = SelfDiscoverFactory(
        training_scenes(settings), settings.episode_steps, perception_config(settings), settings.intrinsic_weight
    )
    repeat = frames_per_action(settings.action, settings.action_repeat)
    return policy_env(factory(), settings.action, policy_keys(settings), repeat, novelty_weight(settings))


if ENV_ID not in registry:  # idempotent; the time limit is inside, on frames (episode_steps)
    register(id=ENV_ID, entry_point=ENTRY_POINT, max_episode_steps=None)
