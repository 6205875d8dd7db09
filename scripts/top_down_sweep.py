"""Scores the top-down level (Fig. 7's "with top-down" rows) for several `TopDownConfig` settings.

Records naive-motion episodes of the named scenes once (the naive motion does not read the perception),
feeds the same frames through `PerceptionStack` for each setting and prints, per setting, the self row's
self share, the out row's out share and E on frames where the arm moves, scored as `selfdisc eval`
scores the top-down level (docs/METHOD.md "Evaluation protocol"). docs/METHOD.md's table of w came from

    python scripts/top_down_sweep.py --scenes proc-val-0,proc-val-1,proc-val-2,proc-val-3,proc-val-4,proc-val-5 \
        --steps 400 --settings '[{"weight": 0.5}, {"weight": 0.4}, {"weight": 0.3}, {"weight": 0.25}, {"weight": 0.2}]'
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from typing import Any

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.policies.naive import NaiveMotion
from selfdisc_gym.wrappers import PerceptionConfig, PerceptionStack

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)


def record(scenes: list[str], steps: int) -> list[list[tuple[dict[str, Any], np.ndarray, bool]]]:
    """(observation, true self mask, arm moving) per frame, one list per scene (seed = its index)."""
    env = gym.make("SelfDiscover-v0")
    out = []
    for seed, scene in enumerate(scenes):
        obs, _ = env.reset(seed=seed, options={"scene": scene})
        policy = NaiveMotion(seed=seed, dt=env.get_wrapper_attr("dt"))
        frames = []
        for _ in range(steps):
            obs, _, _, _, info = env.step(policy(obs))
            frames.append((obs, info["seg"] == 1, bool(info["arm_moving"])))
        out.append(frames)
    env.close()
    return out


def score(episodes: list, setting: dict[str, Any]) -> tuple[float, float, float]:
    """(self row self %, out row out %, mean E on moving frames) of the top-down map."""
    base = PerceptionConfig()
    cfg = dataclasses.replace(base, top_down=dataclasses.replace(base.top_down, **setting))
    hit_self = n_self = hit_out = n_out = 0
    e_moving: list[float] = []
    for frames in episodes:
        stack = PerceptionStack(frames[0][0]["image"].shape[:2], frames[0][0]["accel"].size, cfg)
        for obs, true_self, moving in frames:
            p = stack.step(obs["image"], obs["accel"], obs["force"], obs["proximity"], obs["ee_uv"], obs["arm_uv"])
            pred_self, pred_out = p.pixel_self > 0.6, p.pixel_self < 0.4
            hit_self += int((pred_self & true_self).sum())
            n_self += int(true_self.sum())
            hit_out += int((pred_out & ~true_self).sum())
            n_out += int((~true_self).sum())
            if moving and (true_self.any() or pred_self.any()):
                e_moving.append(float((pred_self & true_self).sum() / (pred_self | true_self).sum()))
    return 100.0 * hit_self / max(n_self, 1), 100.0 * hit_out / max(n_out, 1), float(np.mean(e_moving))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", required=True, help="comma-separated scene names")
    ap.add_argument("--steps", type=int, default=400, help="frames per scene")
    ap.add_argument("--settings", default="[{}]", help="JSON list of TopDownConfig overrides")
    args = ap.parse_args()
    settings = json.loads(args.settings)
    if not isinstance(settings, list) or not all(isinstance(s, dict) for s in settings):
        raise SystemExit("--settings must be a JSON list of objects, e.g. '[{\"weight\": 0.3}]'")
    episodes = record([s.strip() for s in args.scenes.split(",") if s.strip()], args.steps)
    for setting in settings:
        self_pct, out_pct, e = score(episodes, setting)
        print(
            f"{json.dumps(setting)}: self row {self_pct:.1f} %, out row {out_pct:.1f} %, E moving {e:.3f}", flush=True
        )


if __name__ == "__main__":
    main()
