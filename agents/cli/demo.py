"""``selfdisc demo``: the command-line options; the demo itself is ``pictures/demo.py``."""

from __future__ import annotations

import argparse
import os

from selfdisc_gym.agents.pictures.video import FORMATS
from selfdisc_gym.agents.policies import NAMES

DEFAULT_SCENE = "paper-8"  # the paper's Fig. 4: one push makes two objects move


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", default=DEFAULT_SCENE, help="scene name (default: %(default)s; try 'illusion')")
    parser.add_argument("--seed", type=int, default=0, help="episode seed (default: 0)")
    parser.add_argument("--steps", type=int, default=900, help="steps at 30 Hz (default: 900 = 30 s)")
    parser.add_argument("--out", default=os.path.join("out", "demo"), help="output directory (default: out/demo)")
    parser.add_argument(
        "--policy",
        default="naive",
        help=f"{', '.join(NAMES)} (the registered policies) or a saved SB3 model (default: naive)",
    )
    parser.add_argument(
        "--format",
        "--video-format",
        dest="format",
        default="mp4",
        choices=FORMATS,
        help="the video: an H.264 MP4 that browsers play, or an animated GIF (default: mp4)",
    )


def run(args: argparse.Namespace) -> int:
    """Entry point of `selfdisc demo`."""
    from selfdisc_gym.agents.extras import require

    require("video", "selfdisc demo", ("imageio", "matplotlib"))
    from selfdisc_gym.agents.pictures.demo import run_demo

    return run_demo(args)
