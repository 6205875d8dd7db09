"""``selfdisc train``: the options (generated from `TrainSettings`) and the entry point.

The training itself is ``training/train.py``; each option is a field of ``training/settings.py``'s
`TrainSettings`, with its help.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from selfdisc_gym.agents.cli.options import add_options, settings_from
from selfdisc_gym.agents.training.settings import TrainSettings
from selfdisc_gym.agents.training.sweep import SweepSettings


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `selfdisc train`: one per field of `TrainSettings`, and the sweep's (`SweepSettings`)."""
    add_options(parser, TrainSettings)
    add_options(parser.add_argument_group("sweep (Ray Tune; training/sweep.py)"), SweepSettings)
    parser.add_argument(
        "--resume-from",
        metavar="CHECKPOINT",
        default=None,
        help="continue a run from its checkpoint (or model.zip) with the same settings; --timesteps counts "
        "the checkpoint's steps (default: start afresh)",
    )


def settings_from_args(args: argparse.Namespace) -> TrainSettings:
    """`TrainSettings` from parsed `selfdisc train` arguments."""
    return settings_from(TrainSettings, args)


def run(args: argparse.Namespace) -> int:
    """Entry point of `selfdisc train`: train, then print where everything went and the held-out result."""
    from selfdisc_gym.agents.extras import require

    require("train", "selfdisc train")
    sweep = settings_from(SweepSettings, args)
    if sweep.active:
        require("ray", "selfdisc train --seeds/--grid (a Ray Tune sweep)")
        from selfdisc_gym.agents.training.sweep import run_sweep, table

        trials = run_sweep(settings_from_args(args), sweep)
        print(table(trials))
        print(f"sweep: {len(trials)} trials; {Path(args.out) / 'sweep.json'}")
        return 0
    from selfdisc_gym.agents.training.train import train

    summary = train(settings_from_args(args), resume_from=getattr(args, "resume_from", None))
    result = summary["eval"]
    print(
        f"trained {summary['timesteps']} steps in {summary['wall_seconds']:.0f} s "
        f"({summary['steps_per_second']:.0f} steps/s); model: {Path(args.out) / 'model.zip'}"
    )
    if result is not None:
        print(
            f"held-out discovery: {result['discovered']}/{result['total']} usable, {result['false']} false, "
            f"median steps to all: {result['median_steps_to_all']}"
        )
    return 0
