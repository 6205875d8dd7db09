"""`curious` with given parameters on training scenes: how its parameters were chosen (docs/TRAINING.md).

Runs `curious` (``--bonus``, ``--min-gain``, ``--reading-frames``; ``--model`` a push-outcome model file,
``fresh`` for an untrained one, default the shipped one) and, with ``--systematic``, `systematic` too, on
the given scenes, seed ``--seed``, and prints each one's discovered, false discoveries and median steps
to all (`selfdisc eval`'s scoring), each scene's steps to all, and curious's pushes by label.

    python scripts/curious_choice.py --scenes proc-train-0..proc-train-19 --bonus 0.5 --systematic
"""

from __future__ import annotations

import argparse
from collections import Counter

from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.evaluate import make_env, parse_scenes
from selfdisc_gym.agents.evaluation.report import median_steps_to_all
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.curious import CuriousConfig, CuriousReach
from selfdisc_gym.agents.policies.push_outcome import OutcomeModel


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", required=True)
    parser.add_argument("--steps", type=int, default=900)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bonus", type=float, default=CuriousConfig.bonus)
    parser.add_argument("--min-gain", type=float, default=CuriousConfig.min_gain)
    parser.add_argument("--reading-frames", type=int, default=CuriousConfig.reading_frames)
    parser.add_argument("--model", default=None, help="a push-outcome model file, or 'fresh'")
    parser.add_argument("--systematic", action="store_true", help="run systematic on the same scenes too")
    args = parser.parse_args()
    scenes = parse_scenes(args.scenes)
    if any("test" in s for s in scenes):
        raise SystemExit("--scenes: parameters are chosen on training scenes only, never a test suite")
    config = CuriousConfig(reading_frames=args.reading_frames, bonus=args.bonus, min_gain=args.min_gain)
    env = make_env(args.steps)
    for name in ("curious", "systematic") if args.systematic else ("curious",):
        records: list[dict] = []
        labels: Counter[int] = Counter()
        for scene in scenes:
            policy = make_policy(name, env, args.seed)
            if isinstance(policy, CuriousReach):
                policy.config = config
                if args.model == "fresh":
                    policy.model = OutcomeModel.fresh(seed=args.seed)
                elif args.model is not None:
                    policy.model = OutcomeModel.load(args.model, seed=args.seed)
            records.append(run_episode(env, policy, scene, args.seed, args.steps))
            if isinstance(policy, CuriousReach):
                labels.update(label for _, label in policy.log)
        found = sum(r["discovered"] for r in records)
        usable = sum(r["usable_total"] for r in records)
        false = sum(len(r["false"]) for r in records)
        extra = f"; pushes by label {dict(sorted(labels.items()))}" if name == "curious" else ""
        print(
            f"{name} {config if name == 'curious' else ''}: {found} of {usable} discovered, {false} false, "
            f"median steps to all {median_steps_to_all(records)}{extra}",
            flush=True,
        )
        print("  steps to all per scene:", [r["steps_to_all"] for r in records], flush=True)


if __name__ == "__main__":
    main()
