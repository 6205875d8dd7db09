"""Settings of `selfdisc train`: `TrainSettings`, the algorithms' hyperparameters and the train/held-out split.

Everything one training run depends on is a field of `TrainSettings` (written to ``train.json``); the
command-line options of ``selfdisc train`` are generated from its fields (``agents/cli/train.py``).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfdisc_gym.agents.policies.actions import ACTIONS
from selfdisc_gym.agents.policies.observation import POLICY_KEYS
from selfdisc_gym.agents.policies.reach import PUSHED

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


def perception_config(settings: TrainSettings) -> Any:
    """The `PerceptionConfig` with the reward terms and weights of ``settings`` (None: all defaults)."""
    if settings.reward_terms is None and not settings.reward_weights:
        return None
    from selfdisc_gym.agents.training.rewards import apply_reward_overrides
    from selfdisc_gym.wrappers import PerceptionConfig

    return apply_reward_overrides(PerceptionConfig(), settings.reward_terms, dict(settings.reward_weights))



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
