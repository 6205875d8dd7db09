"""Plots the learning curve of `selfdisc train` runs against baselines evaluated on the same scenes.

Reads each run's ``OUT/eval/evaluations.json`` (the training-time evaluation: usable objects discovered
per checkpoint) and, for the baselines, a ``selfdisc eval`` ``results.json`` on the same scenes, seeds and
length, and draws discovered objects against decisions, one line per run and one horizontal line per
baseline. Runs whose directory names differ only in a trailing ``_s<seed>`` (``v10_rnd_s0``,
``v10_rnd_s1``) are one group: one colour, and a row of the printed Markdown table (every seed's
count at each evaluated decision, then the group's mean). docs/figures/learning_curve_v03.png came from

    python scripts/learning_curve.py runs/v03_belief_s0 runs/v03_belief_s1 runs/v03_belief_s2 \
        --baselines runs/v03_val300_baselines/results.json --label learned=ppo-reach \\
        --out docs/figures/learning_curve_v03.png
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise SystemExit(f"{path}: cannot read it as JSON ({err})") from None


def curve(run: Path) -> tuple[list[int], list[int], int]:
    """(decisions, discovered, total usable) of a training run's evaluations, in order."""
    data = _read_json(run / "eval" / "evaluations.json")
    if not isinstance(data, list) or not data:
        raise SystemExit(f"{run / 'eval' / 'evaluations.json'}: expected a non-empty list of evaluations")
    try:
        rows = sorted((int(e["summary"]["timesteps"]), int(e["summary"]["discovered"])) for e in data)
        total = int(data[0]["summary"]["total"])
    except (KeyError, TypeError, ValueError) as err:
        raise SystemExit(f"{run}: an evaluation lacks summary.timesteps/discovered/total ({err})") from None
    return [t for t, _ in rows], [d for _, d in rows], total


def group_of(run: Path) -> str:
    """The run's group: its directory name without a trailing ``_s<seed>``."""
    return re.sub(r"_s\d+$", "", run.name)


def table(curves: dict[Path, tuple[list[int], list[int]]]) -> str:
    """Markdown table: per group, every seed's count at each decision evaluated in all its runs, and the mean."""
    groups: dict[str, list[Path]] = {}
    for run in curves:
        groups.setdefault(group_of(run), []).append(run)
    steps = sorted(set.intersection(*(set(x) for x, _ in curves.values())))
    lines = ["| runs | " + " | ".join(str(t) for t in steps) + " |", "|---|" + "---|" * len(steps)]
    for name, runs in groups.items():
        cells = []
        for t in steps:
            found = [dict(zip(*curves[run], strict=True))[t] for run in runs]
            cells.append(
                ", ".join(str(f) for f in found) + (f" (mean {sum(found) / len(found):.1f})" if len(found) > 1 else "")
            )
        lines.append(f"| {name} ({', '.join(r.name for r in runs)}) | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def baselines(path: Path) -> dict[str, int]:
    """Policy -> usable objects discovered, from a ``selfdisc eval`` results.json's "policies" section."""
    data = _read_json(path)
    try:
        return {name: int(p["discovered"]) for name, p in data["policies"].items()}
    except (KeyError, TypeError, ValueError) as err:
        raise SystemExit(f"{path}: expected 'policies' -> name -> discovered ({err})") from None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="selfdisc train output directories")
    parser.add_argument("--baselines", type=Path, help="a selfdisc eval results.json on the same scenes")
    parser.add_argument("--out", type=Path, required=True, help="the PNG to write")
    parser.add_argument(
        "--label", action="append", default=[], help="NAME=TEXT: the legend's text for baseline NAME (repeatable)"
    )
    args = parser.parse_args()
    labels: dict[str, str] = {}
    for item in args.label:
        name, sep, text = item.partition("=")
        if not sep or not name or not text:
            raise SystemExit(f"--label: expected NAME=TEXT, got {item!r}")
        labels[name] = text

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.0, 4.0), dpi=120)
    total = None
    curves: dict[Path, tuple[list[int], list[int]]] = {}
    colours: dict[str, str] = {}
    for run in args.runs:
        x, y, total = curve(run)
        curves[run] = (x, y)
        colour = colours.setdefault(group_of(run), f"C{len(colours)}")
        nth = sum(group_of(r) == group_of(run) for r in curves) - 1  # this run's place in its group
        ax.plot(x, y, marker="os^vD"[nth % 5], color=colour, label=run.name)
    if args.baselines is not None:
        for (name, found), style in zip(sorted(baselines(args.baselines).items()), ("--", ":", "-."), strict=False):
            ax.axhline(found, linestyle=style, color="grey", label=f"{labels.get(name, name)} ({found})")
    ax.set_xlabel("decisions (PPO timesteps)")
    ax.set_ylabel(f"usable objects discovered (of {total})")
    ax.set_title("proc-val-0..19, 300 frames: learning curve against baselines")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out)
    print(table(curves))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
