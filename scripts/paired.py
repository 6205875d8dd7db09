"""A paired comparison of two policies' runs from one `selfdisc eval` output folder (its ``runs/``).

For every (scene, seed) both policies ran (all seeds together, then each seed): each one's steps to discover every usable object (a run that
never did counts as the episode's length + 1, as `selfdisc eval`'s median counts it as longer than any),
discovered and false discoveries. Prints each policy's totals and median steps to all, every pair's
difference, the median and the mean of the paired differences (A - B), each with its percentile-bootstrap
95 % interval
(resampling the pairs, ``--boot`` draws from a generator seeded by ``--seed``), and the wins each way.

    python scripts/paired.py OUT curious systematic
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def _steps(rec: dict) -> float:
    return float(rec["steps_to_all"]) if rec["steps_to_all"] is not None else float(rec["n_steps"]) + 1.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", help="a `selfdisc eval --out` folder")
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--boot", type=int, default=10000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    runs: dict[str, dict[tuple[str, int], dict]] = {args.a: {}, args.b: {}}
    for path in sorted((Path(args.out) / "runs").glob("*.json")):
        rec = json.loads(path.read_text())
        if rec.get("policy") in runs:
            runs[rec["policy"]][(rec["scene"], int(rec["seed"]))] = rec
    pairs = sorted(set(runs[args.a]) & set(runs[args.b]))
    if not pairs:
        raise SystemExit(f"no (scene, seed) with runs of both {args.a!r} and {args.b!r} in {args.out}/runs")
    seeds = sorted({seed for _, seed in pairs})
    for which in [None, *seeds] if len(seeds) > 1 else [None]:
        chosen = [p for p in pairs if which is None or p[1] == which]
        for name in (args.a, args.b):
            recs = [runs[name][p] for p in chosen]
            found = sum(int(r["discovered"]) for r in recs)
            usable = sum(int(r["usable_total"]) for r in recs)
            false = sum(len(r["false"]) for r in recs)
            steps = [_steps(r) for r in recs]
            print(
                f"{'all seeds' if which is None else f'seed {which}'}, {name}: {found} of {usable} discovered, "
                f"{false} false, median steps to all {np.median(steps):.1f}"
            )
    diff = np.array([_steps(runs[args.a][p]) - _steps(runs[args.b][p]) for p in pairs])
    print("pairs (scene, seed, A - B):", [(s, seed, int(d)) for (s, seed), d in zip(pairs, diff, strict=True)])
    rng = np.random.default_rng(args.seed)
    draws = diff[rng.integers(0, len(diff), size=(args.boot, len(diff)))]
    lo, hi = np.percentile(np.median(draws, axis=1), [2.5, 97.5])
    mlo, mhi = np.percentile(draws.mean(axis=1), [2.5, 97.5])
    print(
        f"{len(pairs)} pairs: median difference ({args.a} - {args.b}) {np.median(diff):.1f} steps, "
        f"95 % bootstrap CI [{lo:.1f}, {hi:.1f}]; mean difference {diff.mean():.1f} steps, 95 % bootstrap CI "
        f"[{mlo:.1f}, {mhi:.1f}]; {args.a} faster in {(diff < 0).sum()}, slower in {(diff > 0).sum()}, "
        f"tied in {(diff == 0).sum()}"
    )


if __name__ == "__main__":
    main()
