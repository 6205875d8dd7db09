"""The ``selfdisc`` command line: ``demo``, ``eval`` and ``train``.

Each subcommand lives in its own module, which provides ``add_arguments(parser)`` and ``run(args)``;
this file only dispatches, so ``selfdisc --help`` stays fast (the modules import lazily).
"""

from __future__ import annotations

import argparse
import importlib
import sys

from selfdisc_gym.agents.extras import MissingExtra

#: subcommand -> (module, one-line help)
COMMANDS = {
    "demo": (
        "selfdisc_gym.agents.cli.demo",
        "one scene with naive motion and perception: video, summary picture, account",
    ),
    "eval": ("selfdisc_gym.agents.cli.eval", "the paper's experiments in simulation: results.json, results.md, plots"),
    "train": ("selfdisc_gym.agents.cli.train", "curiosity-driven training with Stable-Baselines3"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="selfdisc", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, metavar="{" + ",".join(COMMANDS) + "}")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    module = importlib.import_module(COMMANDS[args.command][0])
    try:
        result = module.run(args)
    except MissingExtra as error:  # an optional dependency: say which extra installs it
        print(f"selfdisc {args.command}: error: {error}", file=sys.stderr)
        return 2
    return int(result or 0)


if __name__ == "__main__":
    sys.exit(main())
