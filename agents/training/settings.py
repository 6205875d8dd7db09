"""Settings of `selfdisc train`: `TrainSettings`, the algorithms' hyperparameters and the train/held-out split.

Everything one training run depends on is a field of `TrainSettings` (written to ``train.json``); the
command-line options of ``selfdisc train`` are generated from its fields (``agents/cli/train.py``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfdisc_gym.agents.fields import command_line, float_pairs, integers, literal_pair, names, option
from selfdisc_gym.agents.policies.actions import ACTIONS
from selfdisc_gym.agents.policies.controllers import PUSHED
from selfdisc_gym.agents.policies.observation import POLICY_KEYS

from selfdisc_gym.scenes import PAPER_SCENE_NAMES

#: Default split: train on sampled layouts and half the paper scenes ...
TRAIN_SCENES = ("random",) + PAPER_SCENE_NAMES[:5]
#: ... and measure discovery during training on the other half, with seeds never used in training.
EVAL_SCENES = PAPER_SCENE_NAMES[5:]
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
    "reach": {
        "n_steps": 64,
        "batch_size": 64,
        "gamma": 0.9,
        "ent_coef": 0.01,
        "policy_kwargs": {"net_arch": {"pi": [128, 128], "vf": [128, 128]}},
    },
}


#: The policy networks: ``mlp`` (SB3's MultiInputPolicy over the flattened observation) or ``slot`` (one
#: scorer shared by the working memory's slots, which also observes its pushes; policies/slot.py).
POLICY_NETS = ("mlp", "slot")


def _reward_terms(text: str) -> tuple[str, ...] | None:
    return None if text.strip() == "wrapper" else names(text)


def _show_terms(value: tuple[str, ...] | None) -> str:
    return "wrapper" if value is None else ",".join(value)


def _show_hyperparam(item: tuple[str, Any]) -> str:
    return f"{item[0]}={item[1]!r}".replace(" ", "")


@dataclass(frozen=True)
class TrainSettings:
    """Everything one training run depends on (written to ``train.json``); each field is an option of
    ``selfdisc train`` (its help below)."""

    algo: str = option("ppo", "RL algorithm", choices=sorted(HYPERPARAMS))
    timesteps: int = option(
        2_000,
        "policy decisions over all workers (SB3 timesteps; a reach option is ~60-150 "
        "frames, a joint or hand decision action-repeat frames)",
    )
    seed: int = option(0, "seed of the learner and the workers (worker i gets seed + i)")
    out: Path = option(Path("runs/train"), "output directory")
    scenes: tuple[str, ...] = option(
        TRAIN_SCENES, "training scenes, comma-separated; one is drawn per episode", parse=names
    )
    n_envs: int = option(2, "SubprocVecEnv workers (1: an in-process DummyVecEnv)")
    episode_steps: int = option(450, "training episode length in frames (the evaluation uses 900)")
    action_repeat: int = option(
        5, "frames each joint or hand decision is held (6 Hz at 5); reach options are already extended in time"
    )
    action: str = option(
        "reach",
        "reach options on the working memory's protoobjects (policies/reach.py), hand "
        "targets (policies/hand.py) or joint velocities",
        choices=ACTIONS,
    )
    policy_net: str = option(
        "mlp",
        "policy network: SB3's MLP (mlp), or one scorer shared by the working memory's "
        "slots that also observes its pushes (slot, policies/slot.py; reach options "
        "with PPO); docs/TRAINING.md",
        choices=POLICY_NETS,
    )
    eval_scenes: tuple[str, ...] = option(EVAL_SCENES, "held-out scenes of the training-time evaluation", parse=names)
    eval_seeds: tuple[int, ...] = option(EVAL_SEEDS, "held-out seeds of the training-time evaluation", parse=integers)
    eval_steps: int = option(300, "steps per held-out evaluation episode (stops once all are discovered)")
    eval_freq: int = option(1_000, "decisions between held-out evaluations, 0 = only at the end")
    checkpoint_freq: int = option(1_000, "decisions between checkpoints")
    intrinsic_weight: float = option(1.0, "weight of the intrinsic reward (SelfPerception's intrinsic_weight)")
    reward_terms: tuple[str, ...] | None = option(
        ("usable_info", "certain_bonus"),
        "intrinsic terms to switch on, the others off, or 'wrapper' for the "
        "wrapper's own switches; docs/TRAINING.md ablation",
        parse=_reward_terms,
        show=_show_terms,
    )
    reward_weights: tuple[tuple[str, float], ...] = option(
        (),
        "term=weight overrides, comma-separated",
        parse=float_pairs,
        show=lambda v: ",".join(f"{k}={w}" for k, w in v),
    )
    hyperparams: tuple[tuple[str, Any], ...] = option(
        (),
        "hyperparameter override name=value (a Python literal) of HYPERPARAMS[algo]; repeat for several",
        parse=literal_pair,
        name="--hp",
        repeat=True,
        show=_show_hyperparam,
    )
    torch_threads: int = option(1, "torch threads of the learner (the workers take the other cores)")
    progress_bar: bool = option(True, "no progress bar", flag="--no-progress")
    verbose: int = option(0, "SB3 verbosity")


def perception_config(settings: TrainSettings) -> Any:
    """The `PerceptionConfig` with the reward terms and weights of ``settings`` (None: all defaults)."""
    if settings.reward_terms is None and not settings.reward_weights:
        return None
    from selfdisc_gym.agents.training.rewards import apply_reward_overrides
    from selfdisc_gym.wrappers import PerceptionConfig

    return apply_reward_overrides(PerceptionConfig(), settings.reward_terms, dict(settings.reward_weights))


def policy_net(settings: TrainSettings) -> str:
    """The policy network ``settings`` resolves to: "slot" or "mlp"."""
    if settings.policy_net not in POLICY_NETS:
        raise ValueError(f"policy_net must be one of {list(POLICY_NETS)}, got {settings.policy_net!r}")
    net = settings.policy_net
    if net == "slot" and (settings.action != "reach" or settings.algo != "ppo"):
        raise ValueError(
            "policy_net 'slot' scores reach options with PPO: it needs --action reach and --algo ppo, "
            f"got --action {settings.action} --algo {settings.algo}"
        )
    return net


def policy_keys(settings: TrainSettings) -> tuple[str, ...]:
    """What the policy observes: ``POLICY_KEYS``, and for `SlotPolicy` also its pushes (``pushed``)."""
    return POLICY_KEYS + ((PUSHED,) if policy_net(settings) == "slot" else ())


def policy_class(settings: TrainSettings) -> Any:
    """What SB3 is given as ``policy``: `SlotPolicy` or the name ``"MultiInputPolicy"``."""
    if policy_net(settings) == "slot":
        from selfdisc_gym.agents.policies.slot import SlotPolicy

        return SlotPolicy
    return "MultiInputPolicy"


def hyperparams_for(settings: TrainSettings) -> dict[str, Any]:
    if settings.algo not in HYPERPARAMS:
        raise ValueError(f"algo must be one of {sorted(HYPERPARAMS)}, got {settings.algo!r}")
    params = json.loads(json.dumps(HYPERPARAMS[settings.algo]))  # deep copy
    if settings.algo == "ppo":
        params.update(json.loads(json.dumps(ACTION_HYPERPARAMS.get(settings.action, {}))))
    for name, value in settings.hyperparams:
        params[name] = value
    return params


def command_for(settings: TrainSettings) -> str:
    """The `selfdisc train` command line that reproduces ``settings`` (options that differ from defaults)."""
    return command_line(["selfdisc", "train"], settings)


def jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, Path):
        return str(value)
    return value


def frames_per_action(action: str, action_repeat: int) -> int:
    """Frames each decision is held: ``action_repeat``, except for reach options (already extended in time)."""
    return 1 if action == "reach" else int(action_repeat)
