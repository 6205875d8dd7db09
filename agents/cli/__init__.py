"""The ``selfdisc`` command line: ``demo``, ``eval`` and ``train``.

Each subcommand lives in its own module, which provides ``add_arguments(parser)`` and ``run(args)``;
this file only dispatches, so ``selfdisc --help`` stays fast (the modules import lazily).

Errors a user can fix (a bad option, a bad file: ValueError, OSError) end with one line on stderr,
``selfdisc <command>: error: ...``, and exit code 2 (1 for OSError); Ctrl-C ends with one line saying
what was kept, and exit code 130 (`main`'s ``handle_errors``). Any other exception is a bug and keeps its
traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from selfdisc_gym.agents.extras import MissingExtra

#: subcommand -> (module, one-line help)
COMMANDS = {
    "demo": (
        "selfdisc_gym.agents.cli.demo",
        "one scene, a policy (default: the paper's naive motion) and the perception: video, summary picture, account",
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


#: What an interrupted command keeps, by subcommand (``{out}``: its --out).
KEPT = {
    "demo": "nothing is kept of an interrupted demo",
    "eval": "the runs that finished are kept in {out}/runs; rerun with --resume to go on",
    "train": "the checkpoints so far are kept in {out}/checkpoints; go on with --resume-from CHECKPOINT",
}
#: Exit code of a run ended by Ctrl-C (128 + SIGINT, as a shell reports it).
INTERRUPTED = 130


def main(argv: list[str] | None = None, *, handle_errors: bool | None = None) -> int:
    """Run ``selfdisc`` on ``argv`` (default: the command line) and return the exit code.

    With ``handle_errors`` (default: only when ``argv`` is None, i.e. the real command line), a
    ValueError or OSError ends in one line on stderr and exit code 2 or 1, Ctrl-C in one line and 130;
    without it they propagate, so a program or a test calling ``main([...])`` sees the exception. A
    missing optional dependency (`MissingExtra`) always ends in one line and exit code 2.
    """
    args = build_parser().parse_args(argv)
    module = importlib.import_module(COMMANDS[args.command][0])
    if handle_errors is None:
        handle_errors = argv is None
    if not handle_errors:
        try:
            return int(module.run(args) or 0)
        except MissingExtra as error:  # an optional dependency: always one line, saying which extra
            print(f"selfdisc {args.command}: error: {error}", file=sys.stderr)
            return 2
    shown = warnings.formatwarning
    warnings.formatwarning = _one_line_warning
    try:
        result = module.run(args)
    except MissingExtra as error:  # an optional dependency: say which extra installs it
        print(f"selfdisc {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        kept = KEPT[args.command].format(out=getattr(args, "out", "."))
        print(f"\nselfdisc {args.command}: interrupted (Ctrl-C); {kept}", file=sys.stderr)
        return INTERRUPTED
    except ValueError as error:
        print(f"selfdisc {args.command}: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:
        print(f"selfdisc {args.command}: error: {error}", file=sys.stderr)
        return 1
    finally:
        warnings.formatwarning = shown
    return int(result or 0)


def _one_line_warning(message: Warning | str, category: type[Warning], *_args: object, **_kwargs: object) -> str:
    return f"selfdisc: warning: {message}\n"


if __name__ == "__main__":
    sys.exit(main())
