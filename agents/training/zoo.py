"""`SelfDiscoverReach-v0`: the whole training stack of `selfdisc train` as one registered env, for rl-zoo3.

rl-zoo3 (and SB3's ``make_vec_env``) wrap the env that ``gym.make`` returns in ``Monitor`` *first*, and
apply a yml's ``env_wrapper`` list on top of it. With the training stack given as an ``env_wrapper`` list,
``Monitor`` would sit under the stack's own episode limit and never see an episode end: its files stay
empty, no episode statistics are logged and an evaluation waiting for an episode end never returns.
Registered here as one env, the stack is under ``Monitor``, which then counts decisions and episodes.
This module is also the ``--conf-file`` of the hyperparameters (`hyperparams`, the package's
``agents/hyperparams/ppo.yml``), so that an install runs rl-zoo3 without a checkout::

    python -m rl_zoo3.train --algo ppo --gym-packages selfdisc_gym.agents.training.zoo \\
        --env SelfDiscoverReach-v0 --conf-file selfdisc_gym.agents.training.zoo --vec-env subproc --seed 0

One step of `SelfDiscoverReach-v0` is one decision (``training/envs.py``'s pipeline, as `selfdisc train`
builds it in each worker): the registered ``SelfDiscover-v0`` limited to ``episode_steps`` frames
(`FrameLimit`: the limit is this env's keyword, so its spec has no ``max_episode_steps`` and
``gym.make(env.spec)`` gives the same env), a scene drawn per episode, `SelfPerception` with the chosen
intrinsic reward terms, `DiscoveryLog`, the decision's controller (`ControllerAction`) and
`PolicyObservation`. The keywords default to `TrainSettings`' defaults (``training/settings.py``);
the yml gives them as ``env_kwargs``. ``render_mode`` and ``video`` add `OverlayRender`
(``pictures/overlay.py``) on `SelfPerception`. ``python -m selfdisc_gym.agents.training.zoo record ...``
runs ``rl_zoo3.record_video`` with the env registered (`main`).
"""

from __future__ import annotations

import dataclasses
import importlib.resources
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
from gymnasium.envs.registration import register, registry

#: The registered id of the pre-wrapped training env.
ENV_ID = "SelfDiscoverReach-v0"
#: Its entry point (a string: registering imports nothing heavy).
ENTRY_POINT = "selfdisc_gym.agents.training.zoo:make_training_env"
#: The rl-zoo3 hyperparameters of the env (package data, ``agents/hyperparams/ppo.yml`` in a checkout).
HYPERPARAMS_FILE = importlib.resources.files("selfdisc_gym.agents") / "hyperparams" / "ppo.yml"


def __getattr__(name: str) -> Any:
    """``hyperparams``: the yml's settings by env id, read afresh on each access (rl-zoo3 updates the
    dict it is given); what ``--conf-file selfdisc_gym.agents.training.zoo`` reads."""
    if name == "hyperparams":
        import yaml  # rl_zoo3's dependency: only rl-zoo3 asks for the hyperparameters

        return yaml.safe_load(HYPERPARAMS_FILE.read_text(encoding="utf-8"))
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def make_training_env(
    *,
    render_mode: str | None = None,
    video: str | None = None,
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

    ``render_mode`` ``"rgb_array"``: `render` returns the camera beside the perception's overlays
    (``pictures/overlay.py``'s `frame_panel`) of the decision's last frame; ``video`` (an ``.mp4`` or
    ``.gif`` file name) gets every frame's panel as the decisions play, at the env's 30 frames per
    second; ``"human"`` needs ``video`` and shows nothing else (no window, no display needed). With
    either, `OverlayRender` sits on `SelfPerception`; without, the stack is `selfdisc train`'s.

    Raises:
        ValueError: a setting of the wrong kind (named, with the value given and what was expected).
    """
    import cv2
    from selfdisc_gym.agents.pictures.overlay import OverlayRender, check_render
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
    try:
        check_render(render_mode, video)
    except ValueError as error:
        raise ValueError(f"{ENV_ID}: {error}") from None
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
    base = factory()
    if render_mode is not None or video is not None:
        base = OverlayRender(base, render_mode=render_mode, video=video)
    return policy_env(base, settings.action, policy_keys(settings), repeat, novelty_weight(settings))


if ENV_ID not in registry:  # idempotent; the time limit is inside, on frames (episode_steps)
    register(id=ENV_ID, entry_point=ENTRY_POINT, max_episode_steps=None)

#: This module's name (``__name__`` is ``__main__`` under ``python -m``).
MODULE = "selfdisc_gym.agents.training.zoo"
#: ``python -m selfdisc_gym.agents.training.zoo``'s usage (`main`).
USAGE = f"""usage: python -m {MODULE} record [rl_zoo3.record_video's options]

Runs rl_zoo3.record_video with {ENV_ID} registered (record_video has no --gym-packages), e.g.
  python -m {MODULE} record --algo ppo --env {ENV_ID} -f logs -n 20 -o videos"""


def main(argv: Sequence[str] | None = None) -> int:
    """``record``: `rl_zoo3.record_video`'s command line, run in this process with the env registered."""
    import runpy
    import sys

    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] != "record":
        asked = args[:1] in (["-h"], ["--help"])
        print(USAGE, file=sys.stdout if asked else sys.stderr)
        return 0 if asked else 2
    from selfdisc_gym.agents.extras import MissingExtra, require

    try:
        require("zoo", f"python -m {MODULE} record")
    except MissingExtra as error:
        print(f"{MODULE}: error: {error}", file=sys.stderr)
        return 2
    saved = sys.argv
    sys.argv = ["rl_zoo3.record_video", *args[1:]]
    try:
        runpy.run_module("rl_zoo3.record_video", run_name="__main__", alter_sys=True)
    finally:
        sys.argv = saved
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
