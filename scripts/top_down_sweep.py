"""Scores the self levels of Fig. 7 for several settings of `TopDownConfig` or `VisualFieldConfig`.

Records naive-motion episodes of the named scenes once (the naive motion does not read the perception),
feeds the same frames through `PerceptionStack` for each setting and prints, per setting, the top-down
level's self row's self share, out row's out share and E on frames where the arm moves, and the same two
shares of the visual field (without top-down), scored as `selfdisc eval` scores them (docs/METHOD.md
"Evaluation protocol"). ``--config`` names the configuration the settings override (``top_down`` by
default, or ``visual_field``). docs/METHOD.md's table of w came from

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


def configure(part: str, setting: dict[str, Any]) -> PerceptionConfig:
    """The default `PerceptionConfig` with ``setting`` applied to its ``part`` (``top_down`` or
    ``visual_field``); an unknown or invalid field is refused naming it."""
    base = PerceptionConfig()
    fields = {f.name for f in dataclasses.fields(getattr(base, part))}
    unknown = sorted(set(setting) - fields)
    if unknown:
        raise SystemExit(f"--settings: {part} has no field {unknown[0]!r}; expected one of {sorted(fields)}")
    try:
        return dataclasses.replace(base, **{part: dataclasses.replace(getattr(base, part), **setting)})
    except (TypeError, ValueError) as err:
        raise SystemExit(f"--settings {json.dumps(setting)}: {err}") from None


def score(episodes: list, cfg: PerceptionConfig) -> tuple[float, float, float, float, float]:
    """(self row self %, out row out %, mean E on moving frames) of the top-down map, then (self row
    self %, out row out %) of the visual field."""
    hit_self = n_self = hit_out = n_out = 0
    vf_self = vf_out = 0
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
            vf_self += int(((p.pixel_self_visual > 0.6) & true_self).sum())
            vf_out += int(((p.pixel_self_visual < 0.4) & ~true_self).sum())
            if moving and (true_self.any() or pred_self.any()):
                e_moving.append(float((pred_self & true_self).sum() / (pred_self | true_self).sum()))
    pct = [
        100.0 * hit / max(n, 1) for hit, n in ((hit_self, n_self), (hit_out, n_out), (vf_self, n_self), (vf_out, n_out))
    ]
    return pct[0], pct[1], float(np.mean(e_moving)), pct[2], pct[3]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", required=True, help="comma-separated scene names")
    ap.add_argument("--steps", type=int, default=400, help="frames per scene")
    ap.add_argument(
        "--config", default="top_down", choices=("top_down", "visual_field"), help="what --settings override"
    )
    ap.add_argument("--settings", default="[{}]", help="JSON list of overrides of the --config's fields")
    args = ap.parse_args()
    if args.steps < 1:
        raise SystemExit(f"--steps: expected an integer >= 1, got {args.steps}")
    try:
        settings = json.loads(args.settings)
    except json.JSONDecodeError as err:
        raise SystemExit(f"--settings: not JSON ({err})") from None
    if not isinstance(settings, list) or not all(isinstance(s, dict) for s in settings):
        raise SystemExit("--settings must be a JSON list of objects, e.g. '[{\"weight\": 0.3}]'")
    configs = [configure(args.config, setting) for setting in settings]  # every setting checked first
    episodes = record([s.strip() for s in args.scenes.split(",") if s.strip()], args.steps)
    for setting, cfg in zip(settings, configs, strict=True):
        self_pct, out_pct, e, vf_self, vf_out = score(episodes, cfg)
        print(
            f"{json.dumps(setting)}: top-down self row {self_pct:.1f} %, out row {out_pct:.1f} %, E moving {e:.3f};"
            f" visual field self row {vf_self:.1f} %, out row {vf_out:.1f} %",
            flush=True,
        )


if __name__ == "__main__":
    main()
