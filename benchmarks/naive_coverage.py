"""How often the naive motion pushes the objects of the paper's scenes: the ground truth discovery needs.

    python benchmarks/naive_coverage.py [--seeds 0 1 2] [--steps 900]

For each seed and each scene paper-1 ... paper-10, one episode of ``NaiveMotion`` (900 steps = 30 s,
the registered episode length); prints per scene which movable objects moved more than 1 cm
(``info["objects"][i]["moved"]``) and were touched, the fraction of frames with a static arm, and the
fraction of the 13 movable objects pushed, per seed and averaged. Fixed objects that moved are reported
(there should be none).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from selfdisc_gym.agents.policies.naive import NaiveMotion

from selfdisc_gym.env import SelfDiscoverEnv


def run_seed(env: SelfDiscoverEnv, seed: int, steps: int, verbose: bool) -> tuple[int, int, float]:
    """(movable objects moved, movable objects in all, mean still fraction) over the ten scenes."""
    moved_total = total = 0
    stills = []
    for k in range(1, 11):
        obs, info = env.reset(seed=seed, options={"scene": f"paper-{k}"})
        policy = NaiveMotion(seed=seed, dt=env.dt)
        touched: set[int] = set()
        still = 0
        for _ in range(steps):
            obs, _, _, _, info = env.step(policy(obs))
            touched |= set(info["touching"])
            still += not info["arm_moving"]
        movable = [o for o in info["objects"] if o["kind"] == "movable"]
        moved = [o for o in movable if o["moved"]]
        fixed_moved = [o["name"] for o in info["objects"] if o["kind"] != "movable" and o["moved"]]
        moved_total += len(moved)
        total += len(movable)
        stills.append(still / steps)
        if verbose:
            names = ", ".join(f"{o['name']}{' (touched)' if o['label'] in touched else ''}" for o in moved)
            print(
                f"  seed {seed} paper-{k}: moved {len(moved)}/{len(movable)} [{names}] still {still / steps:.2f}"
                + (f" FIXED MOVED {fixed_moved}" if fixed_moved else "")
            )
    return moved_total, total, float(np.mean(stills))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--steps", type=int, default=900)
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args()
    env = SelfDiscoverEnv()
    rates = []
    t0 = time.perf_counter()
    for seed in args.seeds:
        moved, total, still = run_seed(env, seed, args.steps, not args.quiet)
        rates.append(moved / total)
        print(f"seed {seed}: {moved}/{total} movable objects pushed (> 1 cm), still {still:.2f}")
    env.close()
    print(
        f"mean fraction pushed over seeds {args.seeds}: {np.mean(rates):.3f} (min {min(rates):.3f});"
        f" {time.perf_counter() - t0:.0f} s"
    )


if __name__ == "__main__":
    main()
