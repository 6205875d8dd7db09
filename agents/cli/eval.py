"""``selfdisc eval``: the command-line options; the evaluation itself is ``evaluation/evaluate.py``."""

from __future__ import annotations

import argparse

DEFAULT_SCENES = "paper-1..paper-10"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="results", help="output directory (default: results/)")
    parser.add_argument("--scenes", default=DEFAULT_SCENES, help="comma-separated scenes or ranges (default: %(default)s)")
    parser.add_argument("--seeds", default="3", help="a count N (seeds 0..N-1) or a comma-separated list (default: 3)")
    parser.add_argument("--steps", type=int, default=900, help="steps per run at 30 Hz (default: 900 = 30 s, the registered limit)")
    parser.add_argument("--policy", default="naive",
                        help="comma-separated: naive, random, or a saved SB3 model path; the first makes the "
                             "Fig. 7 table (default: naive)")
    parser.add_argument("--resume", action="store_true", help="skip runs already saved in OUT/runs/")
    parser.add_argument("--no-illusion", action="store_true", help="skip the illusion scene")
    parser.add_argument("--report-name", default="results.md", help="name of the Markdown report in OUT (default: results.md)")
    parser.add_argument("--notes", default=None, help="a Markdown file appended to the report as hand-written notes")


def run(args: argparse.Namespace) -> int:
    """Entry point of `selfdisc eval`: the evaluation, with the figures drawn by ``pictures/plots.py``."""
    from selfdisc_gym.agents.evaluation.evaluate import evaluate
    from selfdisc_gym.agents.pictures.plots import make_all

    return evaluate(args, draw=make_all)
