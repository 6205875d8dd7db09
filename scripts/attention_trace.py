"""Where an object the perception never discovers is lost: segmented, salient, a candidate, attended?

Runs a policy (the oracle by default: it pushes every object, so a miss is the perception's) on one scene
and follows, frame by frame, each usable object the episode never discovers (or the objects of
``--labels``) through the attention layer, reading the perception's own state beside the ground truth
(``info["seg"]``, here only to know which pixels are the object's):

* *in view*: the object's pixels at the working resolution (at least 5);
* *segmented*: a kept segment (``Segments.ids``) holds the plurality of them, and its share of them;
* *salient*: that segment is salient by contrast and colour bias (``Segments.salient``) and scores
  ``min_saliency`` or more (what ``WorkingMemory._candidates`` asks first);
* *attended*: a working-memory slot holds that segment this frame;
* the full memory's replacement bar: the weakest replaceable slot's saliency times ``replace_margin``
  (a candidate must score above it to take that slot when no slot is free).

Printed: per object the number of frames of each, and every ``--every`` frames a line with the segment's
score, the bar and the slots' matched labels. The working memory's method is wrapped to read its
segments (nothing under ``wrappers/`` is changed). issue 31's trace came from

    python scripts/attention_trace.py --scene proc-clutter-val-0 --steps 1800
"""

from __future__ import annotations

import argparse
from typing import Any

import cv2
import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode
from selfdisc_gym.agents.evaluation.eval_env import make_env
from selfdisc_gym.agents.evaluation.metrics import match_label
from selfdisc_gym.agents.policies import make_policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", required=True)
    parser.add_argument("--steps", type=int, default=1800)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--policy", default="oracle")
    parser.add_argument("--labels", default="", help="comma-separated seg labels to follow (none: the missed ones)")
    parser.add_argument("--every", type=int, default=60)
    args = parser.parse_args()
    env = make_env(args.steps)
    stack = env.get_wrapper_attr("stack")
    memory = stack.attention.memory
    config = stack.attention.config
    seen: dict[str, Any] = {}
    inner = memory.update

    def update(segs: Any) -> Any:
        seen["segs"] = segs
        return inner(segs)

    memory.update = update
    frames: list[dict[str, Any]] = []

    def collect(step: int, _obs: Any, info: Any, _events: list) -> None:
        segs = seen["segs"]
        small = cv2.resize(info["seg"].astype(np.int32), segs.labels.shape[::-1], interpolation=cv2.INTER_NEAREST)
        weak = np.where(memory.age >= config.min_age, memory.sal, np.inf)
        bar = float(np.min(weak)) * config.replace_margin if memory.valid.all() else 0.0
        slots = [
            match_label(po["mask"], info["seg"]) for po in info["perception"]["protoobjects"] if np.size(po["mask"])
        ]
        frames.append({"step": step, "small": small, "segs": segs, "bar": bar, "slots": slots})

    policy = make_policy(args.policy, env, args.seed)
    try:
        rec = run_episode(env, policy, args.scene, args.seed, args.steps, on_step=collect)
    finally:
        env.close()
    objects = {int(o["label"]): o for o in rec["objects"]}
    found = {lbl: o["discovered_step"] for lbl, o in objects.items() if o["discovered_step"] is not None}
    follow = (
        [int(x) for x in args.labels.split(",") if x.strip()]
        if args.labels
        else [lbl for lbl, o in objects.items() if o["usable"] and lbl not in found]
    )
    print(f"{args.scene} seed {args.seed}, {args.policy}: discovered {sorted(found.items())}; following {follow}")
    for lbl in follow:
        counts = dict.fromkeys(("in view", "segmented", "salient", "attended"), 0)
        print(f"label {lbl}: {objects[lbl]['name']} ({objects[lbl]['kind']})")
        for f in frames:
            pix = f["small"] == lbl
            n = int(pix.sum())
            if n < 5:
                continue
            counts["in view"] += 1
            segs = f["segs"]
            under = segs.labels[pix]
            kept = np.isin(under, segs.ids)
            line = f"  step {f['step']}: {n} px"
            if kept.any():
                top = int(np.bincount(under[kept]).argmax())
                share = float(np.mean(under == top))
                j = int(np.flatnonzero(segs.ids == top)[0])
                score, salient = float(segs.seg_score[j]), bool(segs.salient[j])
                on_object = float(np.mean(f["small"][segs.labels == top] == lbl))
                counts["segmented"] += share >= 0.5
                ok = salient and score >= config.min_saliency
                counts["salient"] += ok and share >= 0.5
                attended = lbl in f["slots"]
                counts["attended"] += attended
                line += (
                    f", segment {top} holds {share:.0%} of it ({on_object:.0%} of the segment is it), score "
                    f"{score:.2f}, salient {salient}, bar {f['bar']:.2f}, attended {attended}"
                )
            else:
                line += ", in no kept segment"
            if f["step"] % args.every == 0:
                print(line + f"; slots hold labels {f['slots']}")
        print(f"  frames: {counts}")


if __name__ == "__main__":
    main()
