"""Does `systematic`'s lowest-id rule profit from ids given most-salient-first? (issue 31's hypothesis)

The rule pushes, among its equally good candidates (`systematic.equally_good`: the fewest pushes), the one
of the lowest protoobject id, i.e. the first attended; the working memory fills its free slots with the
most salient segments first. Here the same rule runs with the order among equals changed:

* ``id``: the rule as shipped (lowest id first);
* ``salient``: the most salient slot first (the working memory's current saliency of the slot's segment);
* ``random``: a random order (a generator seeded by the episode's seed);

and every decision with at least two candidates records whether the lowest id is also the most salient,
and whether it came before the episode had found every usable object (only those can change the steps
to all). Printed per order: usable objects discovered, false discoveries, median steps to all
(`selfdisc eval`'s scoring), each scene's steps to all, and the share of ties where the lowest id is the
most salient (all ties, and those before everything was found). docs' figures came from

    python scripts/id_order.py --scenes proc-train-0..proc-train-19,proc-val-0..proc-val-19 --steps 900
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.evaluate import make_env, parse_scenes
from selfdisc_gym.agents.evaluation.report import median_steps_to_all
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.systematic import SystematicReach, equally_good

ORDERS = ("id", "salient", "random")


class Ordered:
    """``policy`` (systematic) breaking its ties by ``order``; logs (frame, lowest id is the most salient)
    for every tie in ``ties``."""

    def __init__(self, policy: SystematicReach, env: Any, order: str, seed: int) -> None:
        if order not in ORDERS:
            raise ValueError(f"--orders: expected some of {list(ORDERS)}, got {order!r}")
        self.policy, self.env, self.order = policy, env, order
        self.rng = np.random.default_rng(seed)
        self.frame = 0
        self.ties: list[tuple[int, bool]] = []
        policy.decide = self.decide

    def reset(self, seed: int | None = None) -> None:
        self.policy.reset(seed=seed)
        self.frame = 0

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        self.frame += 1
        return self.policy(obs)

    def decide(self, obs: dict[str, Any]) -> int:
        policy = self.policy
        memory = policy.driver.memory
        assert memory is not None and policy.driver.ids is not None
        options = equally_good(obs["objects"], policy.driver.ids(), memory.counts, memory.swept, policy.config)
        if len(options) < 2:
            return options[0]
        sal = self.env.get_wrapper_attr("stack").attention.memory.sal
        salient = max(options, key=lambda s: (sal[s], -s))
        self.ties.append((self.frame, salient == options[0]))
        if self.order == "salient":
            return salient
        if self.order == "random":
            return int(options[int(self.rng.integers(len(options)))])
        return options[0]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", required=True)
    parser.add_argument("--steps", type=int, default=900)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--orders", default=",".join(ORDERS))
    args = parser.parse_args()
    scenes = parse_scenes(args.scenes)
    env = make_env(args.steps)
    for order in args.orders.split(","):
        records, agree, agree_before = [], [], []
        for scene in scenes:
            policy = make_policy("systematic", env, args.seed)
            assert isinstance(policy, SystematicReach)
            ordered = Ordered(policy, env, order, args.seed)
            rec = run_episode(env, ordered, scene, args.seed, args.steps)
            records.append(rec)
            done = args.steps + 1 if rec["steps_to_all"] is None else int(rec["steps_to_all"])
            agree += [a for _, a in ordered.ties]
            agree_before += [a for f, a in ordered.ties if f <= done]
        found = sum(r["discovered"] for r in records)
        usable = sum(r["usable_total"] for r in records)
        false = sum(len(r["false"]) for r in records)
        share = float(np.mean(agree)) if agree else float("nan")
        before = float(np.mean(agree_before)) if agree_before else float("nan")
        print(
            f"{order}: {found} of {usable} discovered, {false} false, median steps to all "
            f"{median_steps_to_all(records)}; lowest id is the most salient at {share:.2f} of {len(agree)} ties, "
            f"{before:.2f} of the {len(agree_before)} before everything was found",
            flush=True,
        )
        print("  steps to all per scene:", [r["steps_to_all"] for r in records], flush=True)


if __name__ == "__main__":
    main()
