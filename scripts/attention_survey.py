"""Which objects attention holds before they are first pushed, by colour family and kind.

An object the working memory never holds before its push can be discovered only if it is attended
while it moves; one attended before can also be found by the contact check (wrappers/interaction.py).
For each scene one episode of a policy (default the oracle, which pushes every object once) is run, and
for every ground-truth object the frames before it first moves are read:

* whether a protoobject's mask covers it (intersection over union above ``--iou``) in any of them;
* its best saliency: the largest, over the frames where at least 80 % of it is in view (the arm does not
  cover it), of the 75th percentile of the saliency map on its visible pixels, the score of a segment
  that covers a quarter of it or more (a percentile, because the segments of the arm or the table,
  upsampled, bleed a working pixel into its rim; a segment it shares with the arm or another object
  counts; ``AttentionConfig.min_saliency`` is the working memory's threshold);
* whether the episode discovered it (movable objects).

Objects are grouped by colour family (each look-alike of ``procedural.LOOKALIKES``, or ``other``) and
kind. Printed: a Markdown table of the groups (objects, held before the push, discovered, and for those
never held the median and range of their best saliency); ``--json`` writes every object's row. The
numbers read ground truth for the survey only; nothing here reaches the perception or the policy.

    python scripts/attention_survey.py --scenes proc-train-0..proc-train-59 --steps 600

(the command of docs/RESULTS.md's survey).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from statistics import median
from typing import Any

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.plan import expand_range
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.wrappers import AttentionConfig, SelfPerception

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)
from selfdisc_gym.procedural import LOOKALIKES


def family(name: str) -> str:
    """The object's look-alike colour (``LOOKALIKES``), or ``other``."""
    return next((colour for colour in LOOKALIKES if name.startswith(colour + " ")), "other")


class Watch:
    """``run_episode``'s ``on_step``: per object, held and best saliency over the frames before it moves."""

    def __init__(self, iou: float) -> None:
        self.iou = iou
        self.rows: dict[int, dict[str, Any]] = {}

    def on_step(self, step: int, obs: Any, info: dict[str, Any], events: list) -> None:
        seg, saliency = info["seg"], np.asarray(info["perception"]["saliency"])
        for obj in info["objects"]:
            row = self.rows.setdefault(
                obj["label"],
                {
                    "name": obj["name"],
                    "kind": obj["kind"],
                    "held": False,
                    "best_saliency": 0.0,
                    "moved_at": None,
                    "most_px": 0,
                },
            )
            if row["moved_at"] is not None:
                continue
            if obj["moved"]:
                row["moved_at"] = step
                continue
            true = seg == obj["label"]
            px = int(np.count_nonzero(true))
            row["most_px"] = max(row["most_px"], px)
            if not px:
                continue
            if px >= 0.8 * row["most_px"]:
                row["best_saliency"] = max(row["best_saliency"], float(np.percentile(saliency[true], 75)))
            for p in info["perception"]["protoobjects"]:
                inter = np.count_nonzero(p["mask"] & true)
                if inter and inter / np.count_nonzero(p["mask"] | true) > self.iou:
                    row["held"] = True
                    break


def survey(policy_name: str, scenes: list[str], seed: int, steps: int, iou: float) -> list[dict[str, Any]]:
    env = SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=steps, depth=True))
    policy = make_policy(policy_name, env, seed)
    out = []
    for scene in scenes:
        watch = Watch(iou)
        record = run_episode(env, policy, scene, seed, steps, on_step=watch.on_step)
        found = {e["label"] for e in record["events"] if e["event"] == "discovered"}
        for label, row in sorted(watch.rows.items()):
            out.append({"scene": scene, "label": label, **row, "discovered": label in found})
        print(f"{scene}: {sum(r['held'] for r in watch.rows.values())} of {len(watch.rows)} held before the push")
    env.close()
    return out


def table(rows: list[dict[str, Any]]) -> str:
    groups: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((family(r["name"]), r["kind"]), []).append(r)
    lines = [
        "| colour | kind | objects | held before the push | discovered | never held: best saliency, median (min-max) |",
        "|---|---|---|---|---|---|",
    ]
    for (colour, kind), rs in sorted(groups.items()):
        never = [r["best_saliency"] for r in rs if not r["held"]]
        spread = f"{median(never):.3f} ({min(never):.3f}-{max(never):.3f})" if never else "-"
        found = str(sum(r["discovered"] for r in rs)) if kind == "movable" else "-"
        lines.append(f"| {colour} | {kind} | {len(rs)} | {sum(r['held'] for r in rs)} | {found} | {spread} |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", required=True, help="comma-separated scenes; a..b ranges as in selfdisc eval")
    ap.add_argument("--policy", default="oracle", help="a selfdisc eval --policy name or model file")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--steps", type=int, default=900)
    ap.add_argument("--iou", type=float, default=0.2, help="overlap of a mask with an object that counts as held")
    ap.add_argument("--json", type=Path, default=None, help="also write every object's row to this file")
    args = ap.parse_args()
    if args.steps < 1:
        ap.error(f"--steps must be a positive integer, got {args.steps}")
    if not 0.0 <= args.iou < 1.0:
        ap.error(f"--iou must be in [0, 1), got {args.iou}")
    scenes = [name for item in args.scenes.split(",") for name in expand_range(item.strip(), "--scenes")]
    rows = survey(args.policy, scenes, args.seed, args.steps, args.iou)
    print(f"min_saliency (AttentionConfig) {AttentionConfig().min_saliency}")
    print(table(rows))
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
