"""`selfdisc train`: curiosity-driven exploration with Stable-Baselines3, from the intrinsic reward alone.

The agent replaces the paper's "preprogrammed naive motion" (section V-B) with a policy that learns to
move so that the perception discovers usable objects sooner. Its reward is the `SelfPerception`
wrapper's intrinsic reward (built from the wrapper's beliefs only; terms and equations in
``wrappers/reward.py``); the environment's own reward is zero. Ground truth is read only to *log* and
*evaluate* discovery (`DiscoveryLog`).

The environments each worker builds are described in ``training/envs.py``; the settings and
hyperparameters in ``training/settings.py``.

PPO by default, SAC with ``--algo sac``; ``MultiInputPolicy`` on the perception maps, the object table
and proprioception. Writes to ``--out``: ``model.zip`` (final), ``checkpoints/``, ``tb/`` (TensorBoard:
``reward/intrinsic_*``, ``reward/extrinsic_*``, ``reward_terms/*``, ``discovery/*``, ``eval/*``),
``eval/evaluations.json`` and ``eval/best_model.zip`` (held-out discovery during training),
``train.json`` (settings, command, wall time, final held-out summary).

``--resume-from CHECKPOINT`` (`train`'s ``resume_from``) continues a run from one of its checkpoints
(or its ``model.zip``) with the same settings: the weights, optimizer state and step count are read
from the file without unpickling anything (``policies/model_file.py``), the settings recorded in it
must equal the ones given (except ``RUN_FIELDS``), and training goes on until ``--timesteps`` in all,
counting the checkpoint's steps.

`selfdisc_gym.agents.policies.learned.load_policy` turns a saved model into ``callable(wrapped_obs) ->
action`` for the evaluation.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
from selfdisc_gym.agents import checks
from selfdisc_gym.agents.policies.actions import controller_config
from selfdisc_gym.agents.storage import save_model, write_json
from selfdisc_gym.agents.training.envs import SelfDiscoverFactory, make_vec_env, policy_env_from
from selfdisc_gym.agents.training.settings import (
    TrainSettings,
    command_for,
    frames_per_action,
    hyperparams_for,
    imitation,
    jsonable,
    novelty_weight,
    perception_config,
    policy_class,
    policy_keys,
    training_scenes,
)

#: Settings a resumed run may change: how long, where, and how it reports (not what it learns).
RUN_FIELDS = ("timesteps", "out", "progress_bar", "verbose", "torch_threads")


def resumable(path: str | Path, settings: TrainSettings) -> Any:
    """The checkpoint at ``path`` read safely (`model_file.ModelFile`), if it was made with ``settings``.

    The file's own numbers are checked as it is read (``model_file.read_model_file``: finite, step
    counters integers in range); here they are checked against the run: fewer steps than
    ``settings.timesteps`` and at most one episode per step, the same frames per decision, controller
    config and observed keys as this run builds, and the same plain hyperparameters (``learning_rate``,
    ``n_steps``, ...) where the file records them.

    Raises:
        ValueError: the file is not a model, or was trained with other settings (the first differing
            field named, with both values), or already holds ``settings.timesteps`` steps.
    """
    from selfdisc_gym.agents.policies.model_file import read_model_file

    file = read_model_file(path)
    recorded = file.meta.get("settings")
    given = jsonable(dataclasses.asdict(settings))
    if isinstance(recorded, dict):
        for name, value in given.items():
            if name not in RUN_FIELDS and name in recorded and recorded[name] != value:
                raise ValueError(
                    f"--resume-from {path}: it was trained with {name} = {recorded[name]!r}, this run has "
                    f"{value!r}; a run continues with the same settings"
                )
    elif file.algo != settings.algo or (file.meta.get("action") or "joint") != settings.action:
        raise ValueError(
            f"--resume-from {path}: it was trained with --algo {file.algo} --action {file.meta.get('action')}, "
            f"this run has --algo {settings.algo} --action {settings.action}"
        )
    done = int(file.data.get("num_timesteps", 0))
    if done >= settings.timesteps:
        raise ValueError(
            f"--resume-from {path}: the checkpoint already holds {done} steps; --timesteps counts them too, "
            f"so ask for more than {done}, got {settings.timesteps}"
        )
    if int(file.data.get("_episode_num", 0)) > done:
        raise ValueError(
            f"--resume-from {path}: _episode_num {file.data['_episode_num']} is more episodes than its {done} steps"
        )
    _same(
        path,
        "selfdisc.action_repeat",
        file.meta.get("action_repeat"),
        frames_per_action(settings.action, settings.action_repeat),
    )
    _same(path, "selfdisc.observation_keys", file.meta.get("observation_keys"), list(policy_keys(settings)))
    built = controller_config(settings.action)
    kept = file.meta.get(settings.action)
    if built is not None and isinstance(kept, dict):
        for name, value in built.items():
            _same(path, f"selfdisc.{settings.action}.{name}", kept.get(name), value)
    for name, value in hyperparams_for(settings).items():
        number = (int, float)
        saved = file.data.get(name)
        if isinstance(value, number) and isinstance(saved, number) and not isinstance(value, bool):
            _same(path, name, saved, value)
    return file


def _same(path: str | Path, field: str, saved: Any, value: Any) -> None:
    """Refuse a checkpoint whose ``field`` (when it records one) differs from this run's ``value``."""
    if saved is not None and saved != value:
        raise ValueError(
            f"--resume-from {path}: it was trained with {field} = {saved!r:.80}, this run has {value!r:.80}; "
            "a run continues with the same settings"
        )


def train(
    settings: TrainSettings,
    factory: Callable[[], gym.Env] | None = None,
    eval_factory: Callable[[], gym.Env] | None = None,
    resume_from: str | Path | None = None,
) -> dict[str, Any]:
    """Train, checkpoint and evaluate; return the run's summary (also written to ``out/train.json``).

    Args:
        settings: the run.
        factory: builds one perception-wrapped training env (default: `SelfDiscoverFactory` over
            ``settings.scenes``); tests pass a synthetic one.
        eval_factory: builds the held-out evaluation env (default: the same with ``eval_steps``).
        resume_from: a checkpoint of a run with the same settings to continue (see the module's docstring).
    """
    import torch
    from selfdisc_gym.agents.training.callbacks import (
        AtomicCheckpointCallback,
        DiscoveryEvalCallback,
        RewardPartsCallback,
    )
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList

    checks.train_settings(settings, scenes=False)
    if factory is None:
        checks.scene_names(training_scenes(settings), "--suite / --scenes")
    if eval_factory is None:
        checks.scene_names(settings.eval_scenes, "--eval-scenes")
    if settings.timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {settings.timesteps}")
    if settings.episode_steps < 1 or settings.eval_steps < 1:
        raise ValueError(
            f"episode_steps and eval_steps must be >= 1, got {settings.episode_steps}, {settings.eval_steps}"
        )
    params = hyperparams_for(settings)
    teacher = imitation(settings)
    resume = resumable(resume_from, settings) if resume_from is not None else None
    torch.set_num_threads(max(1, settings.torch_threads))
    out = Path(settings.out)
    out.mkdir(parents=True, exist_ok=True)
    perception = perception_config(settings)
    if factory is None:
        factory = SelfDiscoverFactory(
            training_scenes(settings), settings.episode_steps, perception, settings.intrinsic_weight
        )
    if eval_factory is None:
        eval_factory = SelfDiscoverFactory(
            settings.eval_scenes, settings.eval_steps, perception, settings.intrinsic_weight
        )

    algo_class = {"ppo": PPO, "sac": SAC}[settings.algo]
    policy = policy_class(settings)
    started = time.perf_counter()
    repeat = frames_per_action(settings.action, settings.action_repeat)
    keys = policy_keys(settings)
    novelty = novelty_weight(settings)
    venv = make_vec_env(factory, settings.n_envs, repeat, settings.action, keys, novelty)
    if settings.reward == "rnd":
        from selfdisc_gym.agents.training.curiosity import RNDReward

        venv = RNDReward(venv, seed=settings.seed, weight=settings.intrinsic_weight)
    try:
        model = algo_class(
            policy,
            venv,
            seed=settings.seed,
            tensorboard_log=str(out / "tb"),
            verbose=settings.verbose,
            device="cpu",
            **params,
        )
        # saved with the model (SB3 stores public attributes), read back by load_policy
        model.selfdisc = {
            "action_repeat": repeat,
            "action": settings.action,
            "hand": controller_config("hand") if settings.action == "hand" else None,
            "reach": controller_config("reach") if settings.action == "reach" else None,
            "command": command_for(settings),
            "settings": jsonable(dataclasses.asdict(settings)),  # what --resume-from compares
            "observation_keys": list(keys),  # load_policy rebuilds the observation space from these
        }
        reward_log = RewardPartsCallback(settings.intrinsic_weight)
        episodes = [(scene, seed) for scene in settings.eval_scenes for seed in settings.eval_seeds]
        evaluation = DiscoveryEvalCallback(
            functools.partial(policy_env_from, eval_factory, settings.action, keys, novelty),
            episodes,
            settings.eval_steps,
            settings.eval_freq if settings.eval_freq > 0 else settings.timesteps + 1,
            out / "eval",
            action_repeat=repeat,
            evaluate_at_start=teacher is not None and resume is None,
        )
        checkpoints = AtomicCheckpointCallback(
            save_freq=max(1, settings.checkpoint_freq // settings.n_envs),
            save_path=str(out / "checkpoints"),
            name_prefix=settings.algo,
        )
        start = 0
        cloned = None
        if resume is not None:
            from selfdisc_gym.agents.policies.model_file import restore

            restore(model, resume)
            start = int(model.num_timesteps)
        elif teacher is not None:  # behaviour cloning first (training/imitation.py); a resumed run has it
            from selfdisc_gym.agents.training.imitation import clone, record_demonstrations

            demos = record_demonstrations(venv, settings.imitate_decisions)
            cloned = clone(model, demos, settings.imitate_epochs, settings.imitate_lr, settings.seed)
            cloned["teacher"] = teacher
            write_json(out / "imitation.json", cloned)
        model.learn(
            total_timesteps=settings.timesteps - start,
            reset_num_timesteps=resume is None,
            callback=CallbackList([reward_log, checkpoints, evaluation]),
            tb_log_name=settings.algo,
            progress_bar=settings.progress_bar,
        )
        save_model(model, out / "model.zip")
        # the final checkpoint, whatever the frequency, so a short run always leaves one
        save_model(model, out / "checkpoints" / f"{settings.algo}_{model.num_timesteps}_steps.zip")
    finally:
        venv.close()
    wall = time.perf_counter() - started
    summary = {
        "settings": jsonable(dataclasses.asdict(settings)),
        "command": command_for(settings),
        "wall_seconds": wall,
        "steps_per_second": (model.num_timesteps - start) / wall,
        "resumed_from": None if resume_from is None else {"path": str(resume_from), "timesteps": start},
        "timesteps": int(model.num_timesteps),
        "intrinsic_mean": reward_log.intrinsic_sum / max(1, reward_log.steps),
        "intrinsic_abs_mean": reward_log.intrinsic_abs_sum / max(1, reward_log.steps),
        "train_episodes": reward_log.episodes,
        "imitation": cloned,
        "eval": evaluation.history[-1]["summary"] if evaluation.history else None,
    }
    write_json(out / "train.json", summary, allow_nan=True)
    return summary
