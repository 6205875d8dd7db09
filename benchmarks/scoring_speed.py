"""How much the evaluation's per-step scoring adds to a wrapped env step.

Runs the wrapped env (naive motion, paper-8) for a few hundred steps, keeping each step's ``info``,
then times ``EpisodeScorer.update`` on the same infos. Prints medians and the ratio scoring / step
(measured in the same run; the machine is shared, read the numbers as sizes).

    python benchmarks/scoring_speed.py [steps]
"""

from __future__ import annotations

import sys
import time

import numpy as np
from selfdisc_gym.agents.evaluation.episode import EpisodeScorer, steps_per_second
from selfdisc_gym.agents.evaluation.evaluate import make_env
from selfdisc_gym.agents.policies import make_policy


def main(steps: int = 300) -> None:
    env = make_env(steps)
    obs, info = env.reset(seed=0, options={"scene": "paper-8"})
    policy = make_policy("naive", env, 0)
    infos, step_times = [], []
    for _ in range(steps):
        t0 = time.perf_counter()
        obs, _r, term, trunc, info = env.step(policy(obs))
        step_times.append(time.perf_counter() - t0)
        infos.append(info)
        if term or trunc:
            break
    scorer = EpisodeScorer(infos[0]["objects"], sample_every=steps_per_second(env))
    score_times = []
    for k, inf in enumerate(infos, start=1):
        t0 = time.perf_counter()
        scorer.update(k, inf)
        score_times.append(time.perf_counter() - t0)
    env.close()
    s, c = float(np.median(step_times)), float(np.median(score_times))
    print(f"wrapped env step (env + perception + policy): median {1e3 * s:.2f} ms ({1 / s:.0f} steps/s)")
    print(f"scoring per step (3 levels, E, discovery, traces): median {1e3 * c:.3f} ms")
    print(f"ratio scoring / step: {c / s:.3f}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 300)
