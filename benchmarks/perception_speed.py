"""Perception speed: median milliseconds per frame of the whole stack and of each layer.

Runs SelfDiscover-v0 with the naive motion at 160x120 and 320x240, records the observations, then
feeds them through ``PerceptionStack`` (the math of ``SelfPerception`` without the Gymnasium
adapter) and prints, per image size, the median time per frame of the whole stack and of each layer
beside the env's own median step time measured in the same run, and their ratio; and, as a reference
measured in the same run on the same frames, the stack with the paper's per-frame O_M
(``InteractionConfig(enabled=False)``, the default before the contact check of wrappers/interaction.py).
Target: at most 2 ms per frame at 160x120.

    python benchmarks/perception_speed.py [--steps 300] [--repeats 5] [--sizes 160x120,320x240]

Timings on a shared machine are noisy; the script reports medians.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.policies.naive import NaiveMotion
from selfdisc_gym.wrappers import PerceptionConfig, PerceptionStack
from selfdisc_gym.wrappers.perception import LAYERS

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)


def measure(width: int, height: int, steps: int, seed: int, repeats: int) -> dict[str, float]:
    env = gym.make("SelfDiscover-v0", image_size=(width, height))
    policy = NaiveMotion(seed=seed, dt=env.get_wrapper_attr("dt"))
    obs, _ = env.reset(seed=seed, options={"scene": "paper-1"})
    frames, env_times = [obs], []
    for _ in range(steps):
        action = policy(obs)
        t0 = time.perf_counter()
        obs, *_ = env.step(action)
        env_times.append(time.perf_counter() - t0)
        frames.append(obs)
    env.close()
    # the defaults, and the per-frame O_M as a reference, passes interleaved so both see the same load
    default = PerceptionConfig()
    per_frame = replace(default, interaction=replace(default.interaction, enabled=False))
    totals: list[float] = []
    layers: dict[str, list[float]] = {name: [] for name in LAYERS}
    reference: list[float] = []
    for _ in range(repeats):  # fresh beliefs each pass; the first frame (no history) is left out
        for config, sink in ((default, totals), (per_frame, reference)):
            stack = PerceptionStack((height, width), frames[0]["accel"].size, config)
            for n, o in enumerate(frames):
                t0 = time.perf_counter()
                p = stack.step(o["image"], o["accel"], o["force"], o["proximity"], o["ee_uv"], o["arm_uv"])
                if n:
                    sink.append(time.perf_counter() - t0)
                    if sink is totals:
                        for name in LAYERS:
                            layers[name].append(p.timings[name])
    out = {
        "env_step": float(np.median(env_times)) * 1e3,
        "perception": float(np.median(totals)) * 1e3,
        "per_frame": float(np.median(reference)) * 1e3,
    }
    out.update({name: float(np.median(v)) * 1e3 for name, v in layers.items()})
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=300, help="env steps recorded per image size")
    ap.add_argument("--sizes", default="160x120,320x240", help="comma-separated WxH image sizes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=5, help="passes of the stack over the recorded frames")
    args = ap.parse_args()
    for size in args.sizes.split(","):
        w, h = (int(x) for x in size.lower().split("x"))
        r = measure(w, h, args.steps, args.seed, args.repeats)
        print(
            f"{w}x{h}: perception {r['perception']:.3f} ms/frame (median of {args.repeats} x {args.steps}), "
            f"env step {r['env_step']:.3f} ms, perception/env = {r['perception'] / r['env_step']:.2f}, "
            f"wrapped env ~{1e3 / (r['perception'] + r['env_step']):.0f} steps/s; per-frame O_M "
            f"{r['per_frame']:.3f} ms (defaults / per-frame = {r['perception'] / r['per_frame']:.2f})"
        )
        for name in LAYERS:
            print(f"    {name:13s} {r[name]:.3f} ms")


if __name__ == "__main__":
    main()
