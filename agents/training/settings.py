"""Settings of `selfdisc train`: `TrainSettings`, the algorithms' hyperparameters and the train/held-out split.

Everything one training run depends on is a field of `TrainSettings` (written to ``train.json``); the
command-line options of ``selfdisc train`` are generated from its fields (``agents/cli/train.py``).

The split (``selfdisc_gym/procedural.py``): training draws its scenes from the ``proc-train`` suite
(``--suite``, plus any ``--scenes``), the training-time evaluation, which picks the best checkpoint,
runs on ``proc-val`` scenes; ``proc-test`` and the paper scenes are never used here.

The reward (``--reward``): ``belief`` is the perception's intrinsic reward with the terms of
``--reward-terms`` (``wrappers/reward.py``; default: only discoveries, ``certain_bonus`` at
P(usable) = 1/2 (``--reward-thresholds``), and the count-based ``push_novelty`` of pushing what is
not yet believed usable, which the training env computes from the decisions), ``rnd`` the
prediction error of random network distillation on the policy's observation
(``training/curiosity.py``), with every perception term off.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfdisc_gym.agents.checks import training_scenes as training_scenes  # defined below both users
from selfdisc_gym.agents.fields import command_line, float_pairs, integers, literal_pair, names, option
from selfdisc_gym.agents.policies.actions import ACTIONS
from selfdisc_gym.agents.policies.controllers import PUSHED, SWEPT
from selfdisc_gym.agents.policies.observation import POLICY_KEYS

from selfdisc_gym.scenes import SUITES

#: Default split: train on the procedural training suite ...
TRAIN_SUITE = "proc-train"
#: ... and measure discovery during training (the learning curve, the best checkpoint) on 20 validation scenes.
EVAL_SCENES = tuple(f"proc-val-{i}" for i in range(20))
EVAL_SEEDS = (1000,)
#: The rewards of ``--reward``: the perception's beliefs, or random network distillation (curiosity.py).
REWARDS = ("belief", "rnd")
#: Reward terms computed by the training env from the decisions, not by the perception (``ControllerAction``).
DECISION_TERMS = ("push_novelty",)
#: Default reward terms: a protoobject id believed usable for the first time (certain_bonus at
#: REWARD_THRESHOLDS), and the novelty of pushing a protoobject not yet believed usable. Certainty gained
#: beyond the discovery (new_knowledge, certain_bonus at 0.9) is not paid: PPO learned to push what was
#: already discovered (CHANGELOG, 0.5.0).
REWARD_TERMS = ("certain_bonus", "push_novelty")
#: Default P(usable) levels of certain_bonus: the discovery itself (P(usable) > 1/2) only.
REWARD_THRESHOLDS = (0.5,)
#: Default weights of the terms (``--reward-weights`` overrides them); the others keep RewardConfig's.
REWARD_WEIGHTS = {"push_novelty": 0.2}

#: Scripted policies ``--imitate`` can clone (training/imitation.py).
IMITATION_TEACHERS = ("systematic",)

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


def _suite(text: str) -> str | None:
    text = text.strip()
    if text == "none":
        return None
    if text not in SUITES:
        raise ValueError(f"--suite: expected one of {list(SUITES)} or 'none', got {text!r}")
    return text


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
    suite: str | None = option(
        TRAIN_SUITE,
        "training suite (selfdisc_gym/procedural.py), or 'none' for --scenes only; train on proc-train only",
        parse=_suite,
        show=lambda v: "none" if v is None else str(v),
    )
    scenes: tuple[str, ...] = option(
        (), "more training scenes, comma-separated; one scene of the suite and these is drawn per episode", parse=names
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
    eval_freq: int = option(500, "decisions between held-out evaluations, 0 = only at the end")
    checkpoint_freq: int = option(500, "decisions between checkpoints")
    intrinsic_weight: float = option(1.0, "weight of the intrinsic reward (SelfPerception's intrinsic_weight)")
    reward: str = option(
        "belief",
        "intrinsic reward: the perception's beliefs (belief, --reward-terms) or random network "
        "distillation on the policy's observation (rnd, training/curiosity.py)",
        choices=REWARDS,
    )
    reward_terms: tuple[str, ...] | None = option(
        REWARD_TERMS,
        "intrinsic terms to switch on, the others off, or 'wrapper' for the "
        "wrapper's own switches; docs/TRAINING.md, Reward",
        parse=_reward_terms,
        show=_show_terms,
    )
    reward_weights: tuple[tuple[str, float], ...] = option(
        (),
        "term=weight overrides, comma-separated",
        parse=float_pairs,
        show=lambda v: ",".join(f"{k}={w}" for k, w in v),
    )
    reward_thresholds: tuple[float, ...] | None = option(
        REWARD_THRESHOLDS,
        "P(usable) levels at which certain_bonus pays once per protoobject, comma-separated "
        "(0.5: only the discovery itself), or 'default' for RewardConfig's (0.5, 0.9)",
        parse=lambda text: None if text.strip() == "default" else tuple(float(t) for t in names(text)),
        show=lambda v: "default" if v is None else ",".join(str(t) for t in v),
    )
    hyperparams: tuple[tuple[str, Any], ...] = option(
        (),
        "hyperparameter override name=value (a Python literal) of HYPERPARAMS[algo]; repeat for several",
        parse=literal_pair,
        name="--hp",
        repeat=True,
        show=_show_hyperparam,
    )
    imitate: str = option(
        "none",
        "scripted policy whose choices start the actor and critic by behaviour cloning before PPO "
        "(systematic; needs --policy-net slot), or none; training/imitation.py",
        choices=("none",) + IMITATION_TEACHERS,
    )
    imitate_decisions: int = option(400, "decisions of the teacher recorded for cloning (not counted in --timesteps)")
    imitate_epochs: int = option(30, "passes over the demonstrations when cloning")
    imitate_lr: float = option(1e-3, "Adam learning rate of the cloning")
    torch_threads: int = option(1, "torch threads of the learner (the workers take the other cores)")
    progress_bar: bool = option(True, "no progress bar", flag="--no-progress")
    verbose: int = option(0, "SB3 verbosity")


def _check_reward(settings: TrainSettings) -> None:
    if settings.reward not in REWARDS:
        raise ValueError(f"reward must be one of {list(REWARDS)}, got {settings.reward!r}")


def perception_config(settings: TrainSettings) -> Any:
    """The `PerceptionConfig` with the reward terms and weights of ``settings`` (None: all defaults);
    with ``reward="rnd"`` every perception term is off (the reward is the RND error alone)."""
    _check_reward(settings)
    from selfdisc_gym.agents.training.rewards import apply_reward_overrides, reward_term_names

    if settings.reward == "rnd":
        terms: tuple[str, ...] | None = ()
    elif settings.reward_terms is None:
        terms = None
    else:
        known = reward_term_names() + DECISION_TERMS
        unknown = [t for t in settings.reward_terms if t not in known]
        if unknown:
            raise ValueError(f"reward terms {unknown} unknown; expected some of {list(known)}")
        terms = tuple(t for t in settings.reward_terms if t not in DECISION_TERMS)
    weights = {k: w for k, w in settings.reward_weights if k not in DECISION_TERMS}
    thresholds = None if settings.reward == "rnd" else settings.reward_thresholds
    if terms is None and not weights and thresholds is None:
        return None
    from selfdisc_gym.wrappers import PerceptionConfig

    return apply_reward_overrides(PerceptionConfig(), terms, weights, thresholds)


def novelty_weight(settings: TrainSettings) -> float:
    """The weight of ``push_novelty`` (0 when the term is off, with ``rnd`` or with the wrapper's terms)."""
    _check_reward(settings)
    if settings.reward != "belief" or settings.reward_terms is None or "push_novelty" not in settings.reward_terms:
        return 0.0
    weights = {**REWARD_WEIGHTS, **dict(settings.reward_weights)}
    weight = float(weights["push_novelty"])
    if not weight >= 0 or weight == float("inf"):
        raise ValueError(f"reward weight for 'push_novelty' must be a finite number >= 0, got {weight}")
    return weight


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
    """What the policy observes: ``POLICY_KEYS``, and for `SlotPolicy` also its pushes and whether its
    last decision was the sweep (``pushed``, ``swept``)."""
    return POLICY_KEYS + ((PUSHED, SWEPT) if policy_net(settings) == "slot" else ())


def policy_class(settings: TrainSettings) -> Any:
    """What SB3 is given as ``policy``: `SlotPolicy` or the name ``"MultiInputPolicy"``."""
    if policy_net(settings) == "slot":
        from selfdisc_gym.agents.policies.slot import SlotPolicy

        return SlotPolicy
    return "MultiInputPolicy"


def imitation(settings: TrainSettings) -> str | None:
    """The teacher to clone before PPO, or None; cloning needs the slot scorer (it observes the pushes)."""
    if settings.imitate == "none":
        return None
    if settings.imitate not in IMITATION_TEACHERS:
        raise ValueError(f"imitate must be 'none' or one of {list(IMITATION_TEACHERS)}, got {settings.imitate!r}")
    if policy_net(settings) != "slot":
        raise ValueError(
            f"--imitate {settings.imitate} clones a choice among the reach options from the pushes it observes: "
            f"it needs --policy-net slot (and so --action reach, --algo ppo), got --policy-net {settings.policy_net}"
        )
    return settings.imitate


#: Keyword arguments of the algorithm that `train` gives itself, never through ``--hp``.
SET_BY_TRAIN = ("self", "policy", "env", "seed", "tensorboard_log", "verbose", "device", "_init_setup_model")


def hyperparam_names(algo: str) -> list[str]:
    """The names ``--hp`` may set for ``algo``: its Stable-Baselines3 constructor's keyword arguments."""
    import inspect

    from stable_baselines3 import PPO, SAC

    cls = {"ppo": PPO, "sac": SAC}[algo]
    return sorted(n for n in inspect.signature(cls).parameters if n not in SET_BY_TRAIN)


def hyperparams_for(settings: TrainSettings) -> dict[str, Any]:
    """The algorithm's keyword arguments: `HYPERPARAMS`, the action's, then ``--hp``'s (each name checked)."""
    if settings.algo not in HYPERPARAMS:
        raise ValueError(f"algo must be one of {sorted(HYPERPARAMS)}, got {settings.algo!r}")
    params = json.loads(json.dumps(HYPERPARAMS[settings.algo]))  # deep copy
    if settings.algo == "ppo":
        params.update(json.loads(json.dumps(ACTION_HYPERPARAMS.get(settings.action, {}))))
    valid = hyperparam_names(settings.algo) if settings.hyperparams else []
    for name, value in settings.hyperparams:
        if name not in valid:
            raise ValueError(
                f"--hp: {name!r} is not a hyperparameter of {settings.algo.upper()}; valid: {', '.join(valid)}"
            )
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
