"""``selfdisc train``: the command-line options and the entry point (the training itself: training/train.py)."""

from __future__ import annotations

import argparse
import ast
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

from selfdisc_gym.agents.training.settings import ACTIONS, HYPERPARAMS, POLICY_NETS, TrainSettings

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
    from selfdisc_gym.agents.training.train import train

    summary = train(settings_from_args(args))
    result = summary["eval"]
    print(f"trained {summary['timesteps']} steps in {summary['wall_seconds']:.0f} s "
          f"({summary['steps_per_second']:.0f} steps/s); model: {Path(args.out) / 'model.zip'}")
    if result is not None:
        print(f"held-out discovery: {result['discovered']}/{result['total']} usable, {result['false']} false, "
              f"median steps to all: {result['median_steps_to_all']}")
    return 0
