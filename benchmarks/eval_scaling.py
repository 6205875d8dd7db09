"""Evaluation throughput with one and two Ray workers, the same runs: does `selfdisc eval --ray` scale?

Starts a local Ray cluster of two CPUs and runs the same plan (``--runs`` naive-motion runs of
``--steps`` steps on the paper scenes, seed 0) through ``agents/evaluation/parallel.py``'s `run_ray`
with at most one run in flight, then at most two; each ``--repeats`` times, alternating, after one
untimed warm-up round that starts the workers. Prints the steps per second of each repeat, the medians
and the ratio of the medians (the target: two workers >= 1.7x one). The runs' records are checked equal
between the two settings (but their wall-clock timing), so both measure the same work::

    python benchmarks/eval_scaling.py                  # 4 runs x 300 steps, 3 repeats
    python benchmarks/eval_scaling.py --runs 6 --steps 600 --repeats 5

On a machine shared with other work the figures are noisy; read them beside the machine's load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from typing import Any


class _Quiet:
    """A progress bar that says nothing (the benchmark prints its own lines)."""

    def update(self, n: int) -> None:
        pass

    def set_postfix_str(self, text: str) -> None:
        pass


def _plan(folder: str, runs: int) -> list[Any]:
    from selfdisc_gym.agents.evaluation.parallel import Run

    from selfdisc_gym.scenes import PAPER_SCENE_NAMES

    scenes = [PAPER_SCENE_NAMES[i % len(PAPER_SCENE_NAMES)] for i in range(runs)]
    return [
        Run(f"{s}__s0__naive_{i}", os.path.join(folder, f"{i}.json"), s, 0, "naive", "naive", False)
        for i, s in enumerate(scenes)
    ]


def measure(runs: int, steps: int, workers: int) -> tuple[float, dict[str, dict]]:
    """(steps per second, records by key) of one pass of the plan with at most ``workers`` runs at once."""
    from selfdisc_gym.agents.evaluation.parallel import run_ray

    with tempfile.TemporaryDirectory() as folder:
        plan = _plan(folder, runs)
        t0 = time.perf_counter()
        records = {run.key: rec for run, rec in run_ray(plan, steps, {"naive": None}, _Quiet(), workers=workers)}
        wall = time.perf_counter() - t0
    for rec in records.values():
        rec.pop("timing")
    return runs * steps / wall, records


def main(argv: list[str] | None = None) -> float:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=4, help="runs per pass (default: 4)")
    parser.add_argument("--steps", type=int, default=300, help="steps per run (default: 300)")
    parser.add_argument("--repeats", type=int, default=3, help="timed passes per setting (default: 3)")
    args = parser.parse_args(argv)
    for name in ("runs", "steps", "repeats"):
        if getattr(args, name) < 1:
            raise SystemExit(f"--{name}: expected a positive number, got {getattr(args, name)}")
    import ray
    from selfdisc_gym.agents.evaluation.parallel import connect

    os.environ.pop("RAY_ADDRESS", None)  # always a local cluster: this measures this machine
    started = connect(num_cpus=2)
    print(
        f"eval scaling: {args.runs} runs x {args.steps} steps, local Ray cluster of 2 CPUs (machine: {os.cpu_count()} cores)"
    )
    try:
        measure(2, 30, 2)  # warm-up: both workers started and imported
        rates: dict[int, list[float]] = {1: [], 2: []}
        reference: dict[int, dict[str, dict]] = {}
        for r in range(args.repeats):
            for workers in (1, 2):
                rate, records = measure(args.runs, args.steps, workers)
                rates[workers].append(rate)
                reference.setdefault(workers, records)
                if records != reference[1]:
                    raise SystemExit("eval scaling: the records differ between the two settings")
                print(
                    f"  repeat {r + 1}, {workers} worker{'s' if workers > 1 else ''}: {rate:7.1f} steps/s", flush=True
                )
    finally:
        if started:
            ray.shutdown()
    one, two = statistics.median(rates[1]), statistics.median(rates[2])
    ratio = two / one
    print(f"median: 1 worker {one:.1f} steps/s, 2 workers {two:.1f} steps/s; ratio {ratio:.2f} (target >= 1.7)")
    return ratio


if __name__ == "__main__":
    main()
