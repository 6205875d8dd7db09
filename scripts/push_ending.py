"""What ending a push once its outcome is read saves (`ReachConfig.end_on_reading`), apart from learning.

Runs a reach policy (``systematic`` by default) on the scenes twice, with its pushes as shipped
(withdrawn out of view after every push) and with ``end_on_reading`` (a push ends at the frame the
perception reads its outcome: the pushed slot's P(usable) passing 0.5 or falling to ``reading_stayed``),
with the same seeds, and prints per setting `selfdisc eval`'s figures: usable objects discovered, false
discoveries, the median steps to all, the AUDC, and the runs paired per scene (steps to all: faster,
slower, tied; the mean difference of the AUDC). Steps per run: ``--steps``, else each scene's suite's own
(900; 1,800 for proc-clutter-*). ``--against OUT`` takes the shipped runs from a `selfdisc eval` output
(``OUT/runs/<scene>__s<seed>__<policy>.json``, the same seed and steps) instead of running them again.
issue 31's figures came from

    python scripts/push_ending.py --scenes proc-val-0..proc-val-19
    selfdisc eval --out val --suite proc-clutter-val:0..9 --policy systematic,oracle --no-illusion
    python scripts/push_ending.py --scenes proc-clutter-val-0..proc-clutter-val-9 --against val
"""

from __future__ import annotations

import argparse
import os
from typing import Any

import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.evaluate import make_env, parse_scenes
from selfdisc_gym.agents.evaluation.metrics import audc_of_runs, record_audc
from selfdisc_gym.agents.evaluation.plan import scene_steps
from selfdisc_gym.agents.evaluation.records import load_record, run_key
from selfdisc_gym.agents.evaluation.report import median_steps_to_all
from selfdisc_gym.agents.policies.controllers import control_period, object_slots, perception_ids
from selfdisc_gym.agents.policies.reach import RandomReach, ReachConfig, camera_unproject
from selfdisc_gym.agents.policies.systematic import SystematicReach

POLICIES = ("systematic", "curious", "random-reach")


def make(name: str, env: Any, seed: int, reach: ReachConfig) -> Any:
    """The reach policy ``name`` (as `make_policy` builds it) with the reach options' config ``reach``."""
    unproject, slots, dt = camera_unproject(env), object_slots(env.observation_space), control_period(env)
    if name == "systematic":
        return SystematicReach(unproject, slots, perception_ids(env), seed=seed, reach_config=reach, dt=dt)
    if name == "curious":
        from selfdisc_gym.agents.policies.curious import CuriousReach
        from selfdisc_gym.agents.policies.slot_features import PerceptionSlots

        ids = perception_ids(env)
        perception = env.get_wrapper_attr("config")
        return CuriousReach(
            unproject, slots, ids, PerceptionSlots(env, ids), perception, seed=seed, reach_config=reach, dt=dt
        )
    if name == "random-reach":
        return RandomReach(unproject, slots, seed=seed, config=reach, dt=dt)
    raise ValueError(f"--policy: expected one of {list(POLICIES)}, got {name!r}")


def saved(out: str, scene: str, seed: int, policy: str, steps: int) -> dict[str, Any]:
    """The run of ``scene`` saved by `selfdisc eval --out out`, checked to be whole and of ``steps`` steps."""
    key = run_key(scene, seed, policy)
    expect = {"key": key, "scene": scene, "seed": seed, "policy": policy, "steps_requested": steps}
    rec = load_record(os.path.join(out, "runs", key + ".json"), expect, need_frames=False)
    if rec is None:
        raise SystemExit(f"--against {out}: no whole run {key} of {steps} steps there")
    return rec


def summary(records: list[dict[str, Any]]) -> str:
    found = sum(r["discovered"] for r in records)
    usable = sum(r["usable_total"] for r in records)
    false = sum(len(r["false"]) for r in records)
    med = median_steps_to_all(records)
    audc = audc_of_runs(records)
    return (
        f"{found} of {usable} discovered, {false} false, median steps to all "
        f"{'never' if med is None else f'{med:.1f}'}, AUDC {audc:.3f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", required=True)
    parser.add_argument("--steps", type=int, default=None, help="steps per run (none: each scene's suite's own)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--policy", default="systematic", choices=POLICIES)
    parser.add_argument("--against", default=None, help="a selfdisc eval --out holding the shipped runs")
    args = parser.parse_args()
    scenes = parse_scenes(args.scenes)
    steps = {scene: scene_steps(scene, args.steps) for scene in scenes}
    env = make_env(max(steps.values()))
    runs: dict[bool, list[dict[str, Any]]] = {}
    try:
        for early in (False, True):
            runs[early] = []
            for scene in scenes:
                if args.against is not None and not early:
                    runs[early].append(saved(args.against, scene, args.seed, args.policy, steps[scene]))
                    continue
                policy = make(args.policy, env, args.seed, ReachConfig(end_on_reading=early))
                rec = run_episode(env, policy, scene, args.seed, steps[scene])
                runs[early].append(rec)
                print(
                    f"  {'end_on_reading' if early else 'as shipped'} {scene}: {rec['discovered']} of "
                    f"{rec['usable_total']}, false {len(rec['false'])}, steps to all {rec['steps_to_all']}, "
                    f"AUDC {record_audc(rec):.3f}",
                    flush=True,
                )
    finally:
        env.close()
    for early in (False, True):
        print(f"{args.policy}, {'end_on_reading' if early else 'as shipped'}: {summary(runs[early])}")
    never = max(steps.values()) + 1

    def done(r: dict[str, Any]) -> int:
        return never if r["steps_to_all"] is None else int(r["steps_to_all"])

    diff = np.array([done(b) - done(a) for a, b in zip(runs[False], runs[True], strict=True)])
    d_audc = [(record_audc(b) or 0.0) - (record_audc(a) or 0.0) for a, b in zip(runs[False], runs[True], strict=True)]
    print(
        f"paired over {len(scenes)} scenes (end_on_reading minus as shipped; never = {never}): faster in "
        f"{int((diff < 0).sum())}, slower in {int((diff > 0).sum())}, tied in {int((diff == 0).sum())}; "
        f"median difference {float(np.median(diff)):.1f} steps, mean AUDC difference {float(np.mean(d_audc)):+.3f}"
    )


if __name__ == "__main__":
    main()
