"""`selfdisc train`: curiosity-driven exploration with Stable-Baselines3, from the intrinsic reward alone.

The agent replaces the paper's "preprogrammed naive motion" (section V-B) with a policy that learns to
move so that the perception discovers usable objects sooner. Its reward is the `SelfPerception`
wrapper's intrinsic reward (built from the wrapper's beliefs only; terms and equations in
``wrappers/reward.py``); the environment's own reward is zero. Ground truth is read only to *log* and
*evaluate* discovery (`DiscoveryLog`).

Pipeline, inside each `SubprocVecEnv` worker (the env is built in the worker, never captured)::

    gym.make("selfdisc_gym:SelfDiscover-v0", max_episode_steps=episode_steps)
      -> SceneSampler (a training scene per episode) -> SelfPerception (config with the reward terms)
      -> DiscoveryLog (ground-truth discovery into info, for logs only)
      -> ReachAction (default: the policy picks a protoobject to push or a sweep; reach_action.py)
         | HandTargetAction + ActionRepeat (``--action hand``) | ActionRepeat (``--action joint``)
      -> PolicyObservation -> Monitor

PPO by default, SAC with ``--algo sac``; ``MultiInputPolicy`` on the perception maps, the object table
and proprioception. Writes to ``--out``: ``model.zip`` (final), ``checkpoints/``, ``tb/`` (TensorBoard:
``reward/intrinsic_*``, ``reward/extrinsic_*``, ``reward_terms/*``, ``discovery/*``, ``eval/*``),
``eval/evaluations.json`` and ``eval/best_model.zip`` (held-out discovery during training),
``train.json`` (settings, command, wall time, final held-out summary).

`load_policy(path, env)` turns a saved model into ``callable(wrapped_obs) -> action`` for the evaluation.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import functools
import json
import time
import zipfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from selfdisc_gym.agents.action_repeat import ActionRepeat
from selfdisc_gym.agents.discovery_log import DiscoveryLog
from selfdisc_gym.agents.hand_action import HandTargetAction, HandTargetConfig, hand_target_velocity
from selfdisc_gym.agents.observation import POLICY_KEYS, PolicyObservation
from selfdisc_gym.agents.reach_action import (PUSHED, PushMemory, ReachAction, ReachConfig, ReachOptions,
                                              camera_unproject, perception_ids)
from selfdisc_gym.agents.scene_sampler import SceneSampler

#: Scenes of the paper (ten discovery experiments, one layout) and the project's extra scenes.
PAPER_SCENES = tuple(f"paper-{i}" for i in range(1, 11))
#: Default split: train on sampled layouts and half the paper scenes ...
TRAIN_SCENES = ("random",) + PAPER_SCENES[:5]
#: ... and measure discovery during training on the other half, with seeds never used in training.
EVAL_SCENES = PAPER_SCENES[5:]
EVAL_SEEDS = (1000,)

#: Hyperparameters per algorithm (SB3 keyword arguments); ``--hp key=value`` overrides them.
HYPERPARAMS: dict[str, dict[str, Any]] = {
    "ppo": {
        "n_steps": 256,  # per worker; 512 decisions (2560 frames at action_repeat 5) per update with two workers
        "batch_size": 128,
        "n_epochs": 10,
        "learning_rate": 3e-4,
        "gamma": 0.98,  # horizon of ~50 decisions (8 s at 6 Hz): a push pays off within a few seconds
        "gae_lambda": 0.95,
        "ent_coef": 0.0,
        "clip_range": 0.2,
        "policy_kwargs": {"net_arch": {"pi": [128, 128], "vf": [128, 128]}, "log_std_init": -0.5},
    },
    "sac": {
        "buffer_size": 100_000,
        "learning_starts": 1_000,
        "batch_size": 256,
        "learning_rate": 3e-4,
        "gamma": 0.98,
        "train_freq": 1,
        "gradient_steps": 1,
        "policy_kwargs": {"net_arch": [128, 128]},
    },
}


#: Overrides of HYPERPARAMS for the reach options: a decision is a whole push (about 2-4 s), so an
#: update needs fewer decisions, the horizon is a few decisions, and the 7-way choice keeps some entropy.
ACTION_HYPERPARAMS: dict[str, dict[str, Any]] = {
    "reach": {"n_steps": 64, "batch_size": 64, "gamma": 0.9, "ent_coef": 0.01,
              "policy_kwargs": {"net_arch": {"pi": [128, 128], "vf": [128, 128]}}},
}


@dataclass(frozen=True)
class TrainSettings:
    """Everything one training run depends on (written to ``train.json``)."""

    algo: str = "ppo"  # "ppo" (default) or "sac"
    timesteps: int = 2_000  # policy decisions (SB3 timesteps) over all workers (a reach option is ~60-150 frames)
    seed: int = 0  # seeds the algorithm and the workers (worker i gets seed + i)
    out: Path = Path("runs/train")  # output directory
    scenes: tuple[str, ...] = TRAIN_SCENES  # training scenes, one drawn per episode
    n_envs: int = 2  # SubprocVecEnv workers (1: DummyVecEnv in-process)
    episode_steps: int = 450  # training episode length in frames (TimeLimit); the evaluation uses 900
    action_repeat: int = 5  # joint/hand actions: frames each is held (ActionRepeat; LearnedPolicy replays it): 6 Hz
    action: str = "reach"  # "reach": options (reach_action.py); "hand": hand targets (hand_action.py); "joint": joint velocities
    policy_net: str = "mlp"  # "mlp": SB3's MultiInputPolicy; "slot": SlotPolicy (slot_policy.py, reach options with PPO); docs/TRAINING.md
    eval_scenes: tuple[str, ...] = EVAL_SCENES  # held-out scenes of the training-time evaluation
    eval_seeds: tuple[int, ...] = EVAL_SEEDS  # held-out seeds of the training-time evaluation
    eval_steps: int = 300  # frames per held-out evaluation episode (stops early once all are discovered)
    eval_freq: int = 1_000  # decisions between held-out evaluations (0: only at the end)
    checkpoint_freq: int = 1_000  # decisions between checkpoints
    intrinsic_weight: float = 1.0  # SelfPerception's intrinsic_weight
    reward_terms: tuple[str, ...] | None = ("usable_info", "certain_bonus")  # terms on (None: the wrapper's default); docs/TRAINING.md ablation
    reward_weights: tuple[tuple[str, float], ...] = ()  # (term, weight) overrides of the reward config
    hyperparams: tuple[tuple[str, Any], ...] = ()  # (name, value) overrides of HYPERPARAMS[algo]
    torch_threads: int = 1  # torch threads in the learner (the workers take the other cores)
    progress_bar: bool = True  # SB3's progress bar (tqdm + rich)
    verbose: int = 0


# --------------------------------------------------------------------------------------- environments


def perception_config(settings: TrainSettings) -> Any:
    """The `PerceptionConfig` with the reward terms and weights of ``settings`` (None: all defaults)."""
    if settings.reward_terms is None and not settings.reward_weights:
        return None
    from selfdisc_gym.agents.reward_overrides import apply_reward_overrides
    from selfdisc_gym.wrappers import PerceptionConfig

    return apply_reward_overrides(PerceptionConfig(), settings.reward_terms, dict(settings.reward_weights))


@dataclass(frozen=True)
class SelfDiscoverFactory:
    """Builds one perception-wrapped SelfDiscover env (picklable: built inside each worker)."""

    scenes: tuple[str, ...]
    episode_steps: int
    perception: Any = None  # PerceptionConfig or None (defaults)
    intrinsic_weight: float = 1.0
    env_kwargs: tuple[tuple[str, Any], ...] = ()

    def __call__(self) -> gym.Env:
        from selfdisc_gym.wrappers import SelfPerception

        env = gym.make(
            "selfdisc_gym:SelfDiscover-v0",
            scene=self.scenes[0],
            max_episode_steps=self.episode_steps,
            **dict(self.env_kwargs),
        )
        env = SceneSampler(env, self.scenes)
        return SelfPerception(env, config=self.perception, intrinsic_weight=self.intrinsic_weight)


#: The action spaces a policy can be trained in: joint velocities, hand targets (hand_action.py), or
#: reach-and-push options on the working memory's protoobjects (reach_action.py).
ACTIONS = ("joint", "hand", "reach")


def policy_env(base: gym.Env, action: str = "joint", keys: Sequence[str] = POLICY_KEYS) -> gym.Env:
    """Stack the logging, the action space and the policy's observation on a perception-wrapped env."""
    if action not in ACTIONS:
        raise ValueError(f"action must be one of {list(ACTIONS)}, got {action!r}")
    env: gym.Env = DiscoveryLog(base)
    if action == "hand":
        env = HandTargetAction(env, HandTargetConfig())
    elif action == "reach":
        env = ReachAction(env, ReachConfig())
    return PolicyObservation(env, keys=tuple(keys))


def frames_per_action(action: str, action_repeat: int) -> int:
    """Frames each decision is held: ``action_repeat``, except for reach options (already extended in time)."""
    return 1 if action == "reach" else int(action_repeat)


def _worker_env(factory: Callable[[], gym.Env], action_repeat: int = 1, action: str = "joint",
                monitor: bool = True, keys: Sequence[str] = POLICY_KEYS) -> gym.Env:
    """Worker entry point: limit native threads, build the env, hold actions, add SB3's Monitor."""
    try:
        import cv2

        cv2.setNumThreads(1)
    except ImportError:  # pragma: no cover - opencv is a dependency
        pass
    env = policy_env(factory(), action, keys)
    if action_repeat > 1:
        env = ActionRepeat(env, action_repeat)
    if monitor:
        from stable_baselines3.common.monitor import Monitor

        env = Monitor(env)
    return env


def make_vec_env(factory: Callable[[], gym.Env], n_envs: int, action_repeat: int = 1, action: str = "joint",
                 keys: Sequence[str] = POLICY_KEYS) -> Any:
    """`SubprocVecEnv` of ``n_envs`` workers (forkserver), or an in-process `DummyVecEnv` for one."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")
    fns = [functools.partial(_worker_env, factory, action_repeat, action, keys=tuple(keys)) for _ in range(n_envs)]
    return DummyVecEnv(fns) if n_envs == 1 else SubprocVecEnv(fns)


# --------------------------------------------------------------------------------------------- training


#: The policy networks: ``mlp`` (SB3's MultiInputPolicy over the flattened observation) or ``slot`` (one
#: scorer shared by the working memory's slots, which also observes its pushes; slot_policy.py).
POLICY_NETS = ("mlp", "slot")


def policy_net(settings: TrainSettings) -> str:
    """The policy network ``settings`` resolves to: "slot" or "mlp"."""
    if settings.policy_net not in POLICY_NETS:
        raise ValueError(f"policy_net must be one of {list(POLICY_NETS)}, got {settings.policy_net!r}")
    net = settings.policy_net
    if net == "slot" and (settings.action != "reach" or settings.algo != "ppo"):
        raise ValueError("policy_net 'slot' scores reach options with PPO: it needs --action reach and --algo ppo, "
                         f"got --action {settings.action} --algo {settings.algo}")
    return net


def policy_keys(settings: TrainSettings) -> tuple[str, ...]:
    """What the policy observes: ``POLICY_KEYS``, and for `SlotPolicy` also its pushes (``pushed``)."""
    return POLICY_KEYS + ((PUSHED,) if policy_net(settings) == "slot" else ())


def policy_class(settings: TrainSettings) -> Any:
    """What SB3 is given as ``policy``: `SlotPolicy` or the name ``"MultiInputPolicy"``."""
    if policy_net(settings) == "slot":
        from selfdisc_gym.agents.slot_policy import SlotPolicy

        return SlotPolicy
    return "MultiInputPolicy"


def _hyperparams(settings: TrainSettings) -> dict[str, Any]:
    if settings.algo not in HYPERPARAMS:
        raise ValueError(f"algo must be one of {sorted(HYPERPARAMS)}, got {settings.algo!r}")
    params = json.loads(json.dumps(HYPERPARAMS[settings.algo]))  # deep copy
    if settings.algo == "ppo":
        params.update(json.loads(json.dumps(ACTION_HYPERPARAMS.get(settings.action, {}))))
    for name, value in settings.hyperparams:
        params[name] = value
    return params


def train(
    settings: TrainSettings,
    factory: Callable[[], gym.Env] | None = None,
    eval_factory: Callable[[], gym.Env] | None = None,
) -> dict[str, Any]:
    """Train, checkpoint and evaluate; return the run's summary (also written to ``out/train.json``).

    Args:
        settings: the run.
        factory: builds one perception-wrapped training env (default: `SelfDiscoverFactory` over
            ``settings.scenes``); tests pass a synthetic one.
        eval_factory: builds the held-out evaluation env (default: the same with ``eval_steps``).
    """
    import torch
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback

    from selfdisc_gym.agents.training_callbacks import DiscoveryEvalCallback, RewardPartsCallback

    if settings.timesteps < 1:
        raise ValueError(f"timesteps must be >= 1, got {settings.timesteps}")
    if settings.episode_steps < 1 or settings.eval_steps < 1:
        raise ValueError(f"episode_steps and eval_steps must be >= 1, got {settings.episode_steps}, {settings.eval_steps}")
    params = _hyperparams(settings)
    torch.set_num_threads(max(1, settings.torch_threads))
    out = Path(settings.out)
    out.mkdir(parents=True, exist_ok=True)
    perception = perception_config(settings)
    if factory is None:
        factory = SelfDiscoverFactory(settings.scenes, settings.episode_steps, perception, settings.intrinsic_weight)
    if eval_factory is None:
        eval_factory = SelfDiscoverFactory(settings.eval_scenes, settings.eval_steps, perception, settings.intrinsic_weight)

    algo_class = {"ppo": PPO, "sac": SAC}[settings.algo]
    policy = policy_class(settings)
    started = time.perf_counter()
    repeat = frames_per_action(settings.action, settings.action_repeat)
    keys = policy_keys(settings)
    venv = make_vec_env(factory, settings.n_envs, repeat, settings.action, keys)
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
            "hand": _jsonable(dataclasses.asdict(HandTargetConfig())) if settings.action == "hand" else None,
            "reach": _jsonable(dataclasses.asdict(ReachConfig())) if settings.action == "reach" else None,
            "command": command_for(settings),
        }
        reward_log = RewardPartsCallback(settings.intrinsic_weight)
        episodes = [(scene, seed) for scene in settings.eval_scenes for seed in settings.eval_seeds]
        evaluation = DiscoveryEvalCallback(
            functools.partial(policy_env_from, eval_factory, settings.action, keys),
            episodes,
            settings.eval_steps,
            settings.eval_freq if settings.eval_freq > 0 else settings.timesteps + 1,
            out / "eval",
            action_repeat=repeat,
        )
        checkpoints = CheckpointCallback(
            save_freq=max(1, settings.checkpoint_freq // settings.n_envs),
            save_path=str(out / "checkpoints"),
            name_prefix=settings.algo,
        )
        model.learn(
            total_timesteps=settings.timesteps,
            callback=CallbackList([reward_log, checkpoints, evaluation]),
            tb_log_name=settings.algo,
            progress_bar=settings.progress_bar,
        )
        model.save(out / "model.zip")
        # the final checkpoint, whatever the frequency, so a short run always leaves one
        model.save(out / "checkpoints" / f"{settings.algo}_{model.num_timesteps}_steps.zip")
    finally:
        venv.close()
    wall = time.perf_counter() - started
    summary = {
        "settings": _jsonable(dataclasses.asdict(settings)),
        "command": command_for(settings),
        "wall_seconds": wall,
        "steps_per_second": model.num_timesteps / wall,
        "timesteps": int(model.num_timesteps),
        "intrinsic_mean": reward_log.intrinsic_sum / max(1, reward_log.steps),
        "intrinsic_abs_mean": reward_log.intrinsic_abs_sum / max(1, reward_log.steps),
        "train_episodes": reward_log.episodes,
        "eval": evaluation.history[-1]["summary"] if evaluation.history else None,
    }
    (out / "train.json").write_text(json.dumps(summary, indent=1))
    return summary


def policy_env_from(factory: Callable[[], gym.Env], action: str = "joint", keys: Sequence[str] = POLICY_KEYS) -> gym.Env:
    """The evaluation env: ``factory()`` with `DiscoveryLog`, the action space and `PolicyObservation`."""
    return policy_env(factory(), action, keys)


def command_for(settings: TrainSettings) -> str:
    """The `selfdisc train` command line that reproduces ``settings`` (options that differ from defaults)."""
    default = TrainSettings()
    words = ["selfdisc", "train"]
    for f in dataclasses.fields(TrainSettings):
        value = getattr(settings, f.name)
        if value == getattr(default, f.name):
            continue
        option = "--" + f.name.replace("_", "-")
        if f.name == "progress_bar":
            words.append("--no-progress")
        elif f.name == "reward_terms" and value is None:
            words += [option, "wrapper"]
        elif f.name == "reward_weights":
            words += [option, ",".join(f"{k}={v}" for k, v in value)]
        elif f.name == "hyperparams":
            for k, v in value:
                words += ["--hp", f"{k}={v!r}".replace(" ", "")]
        elif isinstance(value, tuple):
            words += [option, ",".join(map(str, value))]
        else:
            words += [option, str(value)]
    return " ".join(words)


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


# ------------------------------------------------------------------------------------------ load_policy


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


# ------------------------------------------------------------------------------------------------- CLI


def _names(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list, got {text!r}")
    return names


def _seeds(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(n) for n in _names(text))
    except ValueError as error:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {text!r}") from error


def _pairs(text: str, cast: Callable[[str], Any]) -> tuple[tuple[str, Any], ...]:
    pairs = []
    for item in _names(text):
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise argparse.ArgumentTypeError(f"expected name=value pairs separated by commas, got {item!r}")
        try:
            pairs.append((name.strip(), cast(value.strip())))
        except (ValueError, SyntaxError) as error:
            raise argparse.ArgumentTypeError(f"bad value in {item!r}: {error}") from error
    return tuple(pairs)


def _reward_terms(text: str) -> tuple[str, ...] | None:
    return None if text.strip() == "wrapper" else _names(text)


def _hyperparam(text: str) -> tuple[str, Any]:
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected name=value, got {text!r}")
    try:
        return name.strip(), ast.literal_eval(value.strip())
    except (ValueError, SyntaxError) as error:
        raise argparse.ArgumentTypeError(f"value of {name.strip()!r} is not a Python literal: {value!r}") from error


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `selfdisc train`."""
    d = TrainSettings()
    parser.add_argument("--algo", choices=sorted(HYPERPARAMS), default=d.algo, help="RL algorithm (default: %(default)s)")
    parser.add_argument("--timesteps", type=int, default=d.timesteps, help="policy decisions over all workers (SB3 timesteps; frames = timesteps x action repeat) (default: %(default)s)")
    parser.add_argument("--seed", type=int, default=d.seed, help="seed of the learner and workers (default: %(default)s)")
    parser.add_argument("--out", type=Path, default=d.out, help="output directory (default: %(default)s)")
    parser.add_argument("--scenes", type=_names, default=d.scenes, help="training scenes, comma-separated (default: " + ",".join(d.scenes) + ")")
    parser.add_argument("--n-envs", type=int, default=d.n_envs, help="SubprocVecEnv workers (default: %(default)s)")
    parser.add_argument("--episode-steps", type=int, default=d.episode_steps, help="training episode length (default: %(default)s)")
    parser.add_argument("--action-repeat", type=int, default=d.action_repeat, help="frames each joint/hand action is held; reach options are already extended in time (default: %(default)s)")
    parser.add_argument("--action", choices=ACTIONS, default=d.action, help="reach options on the working memory's protoobjects, hand targets or joint velocities (default: %(default)s)")
    parser.add_argument("--policy-net", choices=POLICY_NETS, default=d.policy_net, help="policy network: SB3's MLP (mlp), or one scorer shared by the working memory's slots that also observes its pushes (slot; reach options with PPO) (default: %(default)s)")
    parser.add_argument("--eval-scenes", type=_names, default=d.eval_scenes, help="held-out scenes for the evaluation callback (default: " + ",".join(d.eval_scenes) + ")")
    parser.add_argument("--eval-seeds", type=_seeds, default=d.eval_seeds, help="held-out seeds (default: " + ",".join(map(str, d.eval_seeds)) + ")")
    parser.add_argument("--eval-steps", type=int, default=d.eval_steps, help="steps per held-out episode (default: %(default)s)")
    parser.add_argument("--eval-freq", type=int, default=d.eval_freq, help="env steps between held-out evaluations, 0 = only at the end (default: %(default)s)")
    parser.add_argument("--checkpoint-freq", type=int, default=d.checkpoint_freq, help="env steps between checkpoints (default: %(default)s)")
    parser.add_argument("--intrinsic-weight", type=float, default=d.intrinsic_weight, help="weight of the intrinsic reward (default: %(default)s)")
    parser.add_argument("--reward-terms", type=_reward_terms, default=d.reward_terms,
                        help="intrinsic terms to switch on, the others off, or 'wrapper' for the wrapper's own "
                             "switches (default: " + ",".join(d.reward_terms or ()) + ")")
    parser.add_argument("--reward-weights", type=functools.partial(_pairs, cast=float), default=(), help="term=weight overrides, comma-separated")
    parser.add_argument("--hp", type=_hyperparam, action="append", default=[], help="hyperparameter override name=value (a Python literal); repeat for several")
    parser.add_argument("--torch-threads", type=int, default=d.torch_threads, help="torch threads of the learner (default: %(default)s)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--verbose", type=int, default=d.verbose, help="SB3 verbosity (default: %(default)s)")


def settings_from_args(args: argparse.Namespace) -> TrainSettings:
    """`TrainSettings` from parsed `selfdisc train` arguments."""
    return TrainSettings(
        algo=args.algo,
        timesteps=args.timesteps,
        seed=args.seed,
        out=Path(args.out),
        scenes=tuple(args.scenes),
        n_envs=args.n_envs,
        episode_steps=args.episode_steps,
        action_repeat=args.action_repeat,
        action=args.action,
        policy_net=args.policy_net,
        eval_scenes=tuple(args.eval_scenes),
        eval_seeds=tuple(args.eval_seeds),
        eval_steps=args.eval_steps,
        eval_freq=args.eval_freq,
        checkpoint_freq=args.checkpoint_freq,
        intrinsic_weight=args.intrinsic_weight,
        reward_terms=None if args.reward_terms is None else tuple(args.reward_terms),
        reward_weights=tuple(args.reward_weights),
        hyperparams=tuple(args.hp),
        torch_threads=args.torch_threads,
        progress_bar=not args.no_progress,
        verbose=args.verbose,
    )


def run(args: argparse.Namespace) -> int:
    """Entry point of `selfdisc train`: train, then print where everything went and the held-out result."""
    summary = train(settings_from_args(args))
    result = summary["eval"]
    print(f"trained {summary['timesteps']} steps in {summary['wall_seconds']:.0f} s "
          f"({summary['steps_per_second']:.0f} steps/s); model: {Path(args.out) / 'model.zip'}")
    if result is not None:
        print(f"held-out discovery: {result['discovered']}/{result['total']} usable, {result['false']} false, "
              f"median steps to all: {result['median_steps_to_all']}")
    return 0
