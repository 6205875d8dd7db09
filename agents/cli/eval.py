"""``selfdisc eval``: the options (generated from `EvalSettings`) and the entry point.

The evaluation itself is ``evaluation/evaluate.py``; the figures are drawn by ``pictures/plots.py``.
"""

from __future__ import annotations

import argparse

from selfdisc_gym.agents.cli.options import add_options, settings_from
from selfdisc_gym.agents.evaluation.evaluate import EvalSettings


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of `selfdisc eval`: one per field of `EvalSettings`."""
    add_options(parser, EvalSettings)


def run(args: argparse.Namespace) -> int:
    """Entry point of `selfdisc eval`: the evaluation, with the figures drawn by ``pictures/plots.py``."""
    from selfdisc_gym.agents.extras import require

    require("train", "selfdisc eval", ("tqdm", "matplotlib"))
    settings = settings_from(EvalSettings, args)
    if settings.ray:
        require("ray", "selfdisc eval --ray", ("ray",))
    from selfdisc_gym.agents.evaluation.evaluate import evaluate
    from selfdisc_gym.agents.pictures.plots import make_all

    return evaluate(settings, draw=make_all)
