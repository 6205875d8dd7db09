"""Where a reach policy's decisions go: each decision against `systematic`'s rule and the pushed object's kind.

For each policy (a `selfdisc eval --policy` name or a model file) and scene, one episode is run and every
decision of the reach options is recorded with

* whether it is one of the options `systematic.equally_good` ranks first in the same state (the push
  counts and the last-decision-was-a-sweep flag of the policy's own history), and if not, whether it
  swept where the rule would push (and whether right after a sweep, where the rule retries), or pushed
  where the rule would sweep or push something else;
* the ground-truth kind of what it pushed (for the trace only; the policy never sees it), overall and
  for the pushes that leave the rule: a movable
  object not yet discovered, one already discovered, a fixed object, a sticker, or the background / arm;
  and whether that object had been pushed before in the episode (under any protoobject id).

Printed per policy: usable objects discovered, the median steps to all (`selfdisc eval`'s), the
counts of both classifications, and the pushes of an object pushed before. docs/history/TRAINING-0.2-0.14.md's trace of version 0.5 came from

    python scripts/decision_trace.py --policy slot-clone,systematic,RUN/checkpoints/ppo_1000_steps.zip \
        --scenes proc-val-0..proc-val-19 --seed 1000 --steps 900

with RUN each training run of that section.
"""

from __future__ import annotations

import argparse
import json
from collections import Counter
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.metrics import match_label
from selfdisc_gym.agents.evaluation.plan import expand_range
from selfdisc_gym.agents.evaluation.report import median_steps_to_all
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.controllers import DrivenPolicy
from selfdisc_gym.agents.policies.systematic import SystematicConfig, equally_good
from selfdisc_gym.wrappers import SelfPerception

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)

BACKGROUND = "background or arm"


class DecisionLog:
    """Wraps a `DrivenPolicy`'s ``decide``: records each decision with systematic's choice set there."""

    def __init__(self, policy: DrivenPolicy) -> None:
        if policy.driver.memory is None or policy.driver.ids is None:
            raise ValueError("decision_trace: the policy must act through reach options with a push memory")
        self.policy = policy
        self.decide = policy.decide
        policy.decide = self._decide
        self.info: dict[str, Any] | None = None
        self.rows: list[dict[str, Any]] = []
        self._last_was_sweep = True
        self._step = 0

    def start(self) -> None:
        self.rows, self.info, self._last_was_sweep, self._step = [], None, True, 0

    def on_step(self, step: int, obs: Any, info: dict[str, Any], events: list) -> None:
        self._step, self.info = step, info

    def _decide(self, obs: dict[str, Any]) -> Any:
        option = int(np.asarray(self.decide(obs)).reshape(-1)[0])
        memory, ids = self.policy.driver.memory, np.asarray(self.policy.driver.ids())
        assert memory is not None
        k = len(ids)
        good = equally_good(obs["objects"], ids, dict(memory.counts), self._last_was_sweep, SystematicConfig())
        label = None
        if option < k and self.info is not None:
            for p in self.info["perception"]["protoobjects"]:
                if p["slot"] == option:
                    label = match_label(p["mask"], self.info["seg"])
        self.rows.append(
            {
                "step": self._step,
                "option": option,
                "sweep": option == k,
                "after_sweep": self._last_was_sweep,
                "good": good,
                "label": label,
            }
        )
        self._last_was_sweep = option == k
        return option


def classify(
    row: dict[str, Any], objects: dict[int, dict], discovered_at: dict[int, int], sweep: int
) -> tuple[str, str]:
    """(against the rule, what was pushed) of one decision row."""
    if row["option"] in row["good"]:
        rule = "follows systematic"
    elif row["sweep"]:  # right after a sweep the rule retries (or pushes what the sweep brought)
        rule = "sweeps where systematic pushes" + (", after a sweep" if row["after_sweep"] else "")
    elif row["good"] == [sweep]:
        rule = "pushes where systematic sweeps"
    else:
        rule = "pushes another protoobject"
    if row["sweep"]:
        return rule, "sweep"
    obj = objects.get(row["label"]) if row["label"] is not None else None
    if obj is None:
        return rule, BACKGROUND
    if obj["kind"] != "movable":
        return rule, obj["kind"]
    found = discovered_at.get(obj["label"])
    return rule, "movable, discovered" if found is not None and found <= row["step"] else "movable, not discovered"


def trace(policy_name: str, scenes: list[str], seed: int, steps: int) -> dict[str, Any]:
    env = SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=steps, depth=True))
    policy = make_policy(policy_name, env, seed)
    if not isinstance(policy, DrivenPolicy):
        raise ValueError(f"decision_trace: {policy_name!r} does not decide on reach options")
    log = DecisionLog(policy)
    records: list[dict[str, Any]] = []
    rules: Counter[str] = Counter()
    pushed: Counter[str] = Counter()
    departed: Counter[str] = Counter()  # what the pushes that leave the rule pushed
    object_pushes = repeats = 0
    for scene in scenes:
        log.start()
        record = run_episode(env, policy, scene, seed, steps, on_step=log.on_step)
        assert log.info is not None
        objects = {o["label"]: o for o in log.info["objects"]}
        discovered_at = {e["label"]: e["step"] for e in record["events"] if e["event"] == "discovered"}
        sweep = int(env.config.attention.n_slots)
        seen: set[int] = set()
        for n, row in enumerate(log.rows):
            rule, what = classify(row, objects, discovered_at, sweep)
            rules[rule] += 1
            if not n:  # the first decision is taken before the first frame's info exists
                continue
            pushed[what] += 1
            if rule != "follows systematic" and what != "sweep":
                departed[what] += 1
            if what not in ("sweep", BACKGROUND):
                object_pushes += 1
                repeats += row["label"] in seen
                seen.add(row["label"])
        records.append(record)
    env.close()
    return {
        "policy": policy_name,
        "discovered": sum(r["discovered"] for r in records),
        "usable": sum(r["usable_total"] for r in records),
        "false": sum(len(r["false"]) for r in records),
        "median_steps_to_all": median_steps_to_all(records),
        "decisions": sum(rules.values()),
        "against_rule": dict(rules),
        "pushed": dict(pushed),
        "pushed_against_rule": dict(departed),
        "object_pushes": object_pushes,
        "repeated_object_pushes": repeats,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--policy", required=True, help="comma-separated policy names or model files")
    ap.add_argument("--scenes", required=True, help="comma-separated scenes; a..b ranges as in selfdisc eval")
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=900)
    ap.add_argument("--json", type=Path, default=None, help="also write the figures to this file")
    args = ap.parse_args()
    scenes = [name for item in args.scenes.split(",") for name in expand_range(item.strip(), "--scenes")]
    out = []
    for name in args.policy.split(","):
        r = trace(name, scenes, args.seed, args.steps)
        out.append(r)
        med = "never" if r["median_steps_to_all"] is None else f"{r['median_steps_to_all']:.1f}"
        print(f"{name}: {r['discovered']} of {r['usable']} discovered, {r['false']} false, median steps to all {med}")
        print(f"  {r['decisions']} decisions: " + ", ".join(f"{k} {v}" for k, v in sorted(r["against_rule"].items())))
        print("  pushed (after the first decision): " + ", ".join(f"{k} {v}" for k, v in sorted(r["pushed"].items())))
        print(
            "  pushed against the rule: " + ", ".join(f"{k} {v}" for k, v in sorted(r["pushed_against_rule"].items()))
        )
        print(f"  pushes of an object: {r['object_pushes']}, of one pushed before: {r['repeated_object_pushes']}")
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
