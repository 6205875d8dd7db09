"""Fit the push-outcome model `curious` starts from, on the perception's own readings of its pushes.

Runs `curious` with a fresh model (every slot's outcome equally likely: the pushes are chosen by cost
and the candidates' order alone) on the given scenes, labels each push by the perception's reading of it
(`push_outcome.label_push`), fits `push_outcome.OutcomeModel` to all of them and saves it (JSON). No
ground truth is read. Prints the labels' counts and, per label, the fitted heads' mean prediction.
The shipped ``agents/models/push_outcome.json`` came from

    python scripts/fit_push_outcome.py --scenes proc-train-0..proc-train-39 --out agents/models/push_outcome.json
"""

from __future__ import annotations

import argparse

import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.evaluate import make_env, parse_scenes
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.curious import CuriousReach
from selfdisc_gym.agents.policies.push_outcome import DISPLACED, NO_READING, STAYED, OutcomeModel


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", required=True)
    parser.add_argument("--steps", type=int, default=900)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--members", type=int, default=5)
    parser.add_argument("--l2", type=float, default=1.0)
    parser.add_argument("--out", required=True)
    args = parser.parse_args()
    if any("test" in s for s in parse_scenes(args.scenes)):
        raise SystemExit("--scenes: the model is fitted on training scenes only, never a test suite")
    env = make_env(args.steps)
    rows, labels = [], []
    for scene in parse_scenes(args.scenes):
        policy = make_policy("curious", env, args.seed)
        assert isinstance(policy, CuriousReach)
        policy.model = OutcomeModel.fresh(args.members, args.l2, args.seed)
        obs_box: dict = {}

        def on_step(step: int, obs: dict, info: dict, events: list, box: dict = obs_box) -> None:
            box["obs"] = obs

        run_episode(env, policy, scene, args.seed, args.steps, on_step=on_step)
        if "obs" in obs_box:  # the last push's reading, at the episode's end
            policy._label_last(policy.driver.observe(obs_box["obs"]), np.asarray(policy.driver.ids()))
        rows += [r for r, _ in policy.log]
        labels += [y for _, y in policy.log]
        print(f"{scene}: {len(policy.log)} pushes, labels {[y for _, y in policy.log]}", flush=True)
    y = np.array(labels)
    x = np.stack(rows)
    counts = {
        name: int((y == v).sum()) for name, v in (("displaced", DISPLACED), ("stayed", STAYED), ("none", NO_READING))
    }
    print(f"{len(y)} pushes: {counts}")
    model = OutcomeModel.fresh(args.members, args.l2, args.seed)
    model.fit(x, y)
    model.read.settle()
    model.displace.settle()
    model.save(args.out)
    pred = model.predict(x)
    for name, v in (("displaced", DISPLACED), ("stayed", STAYED), ("none", NO_READING)):
        sel = y == v
        if sel.any():
            print(
                f"  {name}: mean P(read) {pred['p_read'][sel].mean():.2f}, "
                f"mean P(displaced | read) {pred['p_displaced'][sel].mean():.2f}"
            )
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
