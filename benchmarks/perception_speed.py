"""Perception speed: median milliseconds per frame of the whole stack and of each layer.

Runs SelfDiscover-v0 (with its depth image, as the evaluation does) with the naive motion at 160x120
and 320x240, records the observations, then feeds them through ``PerceptionStack`` (the math of ``SelfPerception`` without the Gymnasium
adapter) and prints, per image size, the median time per frame of the whole stack and of each layer
beside the env's own median step time measured in the same run, and their ratio; and, as a reference
measured in the same run on the same frames, the stack with the paper's per-frame O_M
(``InteractionConfig(enabled=False)``, the default before the contact check of wrappers/interaction.py).
Target: at most 2 ms per frame at 160x120.

``--against PATH`` measures a change: PATH is another checkout of this repository (for example
``git worktree add ../ref v0.8``), whose ``wrappers`` package is imported (its code runs) and whose
default stack steps in lockstep with this one on every frame, so both see the same load (it gets the depth image when its
``step`` takes one); the script prints both medians, their ratio and the median of the per-frame ratios,
and whether every output of every frame is equal (a speed-only change must keep them equal).

    python benchmarks/perception_speed.py [--steps 300] [--repeats 5] [--sizes 160x120,320x240] [--against PATH]

Timings on a shared machine are noisy; the script reports medians.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import inspect
import sys
import time
from dataclasses import replace
from pathlib import Path
from types import ModuleType
from typing import Any

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.policies.naive import NaiveMotion
from selfdisc_gym.wrappers import PerceptionConfig, PerceptionStack
from selfdisc_gym.wrappers.perception import LAYERS

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)


def load_against(path: str) -> ModuleType:
    """The ``wrappers`` package of the checkout at ``path``, imported as ``_against_wrappers`` (its
    modules import each other relatively, so none of this checkout's code is mixed in)."""
    root = Path(path).expanduser().resolve()
    init = root / "wrappers" / "__init__.py"
    if not init.is_file():
        raise SystemExit(f"--against: {path!r} has no wrappers/__init__.py; expected a checkout of this repository")
    name = "_against_wrappers"
    for loaded in [m for m in sys.modules if m == name or m.startswith(name + ".")]:
        del sys.modules[loaded]  # an earlier --against's modules would answer this one's imports
    spec = importlib.util.spec_from_file_location(name, init, submodule_search_locations=[str(init.parent)])
    if spec is None or spec.loader is None:
        raise SystemExit(f"--against: cannot import {init}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    if not hasattr(module, "PerceptionStack") or not hasattr(module, "PerceptionConfig"):
        raise SystemExit(f"--against: {init} defines no PerceptionStack and PerceptionConfig")
    return module


def same_percept(a: Any, b: Any) -> bool:
    """Every field of two percepts equal (arrays bit for bit, NaN equal to NaN), timings aside."""
    for field in dataclasses.fields(a):
        if field.name == "timings":
            continue
        x: Any = getattr(a, field.name)
        y: Any = getattr(b, field.name, None)
        if isinstance(x, list) != isinstance(y, list) or (isinstance(x, list) and len(x) != len(y)):
            return False
        for u, v in zip(x, y, strict=True) if isinstance(x, list) else [(x, y)]:
            u, v = np.asarray(u), np.asarray(v)
            if u.shape != v.shape or u.dtype != v.dtype or not np.array_equal(u, v, equal_nan=u.dtype.kind == "f"):
                return False
    return True


def measure(
    width: int, height: int, steps: int, seed: int, repeats: int, against: ModuleType | None = None
) -> dict[str, float]:
    env = gym.make("SelfDiscover-v0", image_size=(width, height), depth=True)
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
    # the defaults, and the per-frame O_M as a reference, stepped in lockstep so both see the same load
    default = PerceptionConfig()
    per_frame = replace(default, interaction=replace(default.interaction, enabled=False))
    layers: dict[str, list[float]] = {name: [] for name in LAYERS}
    configs: list[tuple[Any, Any]] = [(PerceptionStack, default), (PerceptionStack, per_frame)]
    if against is not None:
        configs.append((against.PerceptionStack, against.PerceptionConfig()))
    times: list[list[float]] = [[] for _ in configs]  # per configuration, seconds per frame
    # the depth image, to every stack whose step takes it (a checkout from before 0.14 does not)
    deep = ["depth" in inspect.signature(kind.step).parameters for kind, _ in configs]
    equal = True
    for r in range(repeats):  # fresh beliefs each pass; the first frame (no history) is left out
        stacks = [kind((height, width), frames[0]["accel"].size, config) for kind, config in configs]
        for n, o in enumerate(frames):
            # the stacks step in lockstep on each frame, in an order that turns each frame, so that
            # every configuration sees the same load and none always runs first on a fresh frame
            percepts: list[Any] = [None] * len(stacks)
            for k in np.roll(np.arange(len(stacks)), n):
                t0 = time.perf_counter()
                extra = {"depth": o["depth"]} if deep[k] else {}
                percepts[k] = stacks[k].step(
                    o["image"], o["accel"], o["force"], o["proximity"], o["ee_uv"], o["arm_uv"], **extra
                )
                if n:
                    times[k].append(time.perf_counter() - t0)
            if n:
                for name in LAYERS:
                    layers[name].append(percepts[0].timings[name])
            if r == 0 and against is not None and equal:
                equal = same_percept(percepts[0], percepts[2])
    out = {
        "env_step": float(np.median(env_times)) * 1e3,
        "perception": float(np.median(times[0])) * 1e3,
        "per_frame": float(np.median(times[1])) * 1e3,
    }
    if against is not None:
        out["against"] = float(np.median(times[2])) * 1e3
        out["against_ratio"] = float(np.median(np.asarray(times[0]) / np.asarray(times[2])))
        out["against_equal"] = float(equal)
    out.update({name: float(np.median(v)) * 1e3 for name, v in layers.items()})
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=300, help="env steps recorded per image size")
    ap.add_argument("--sizes", default="160x120,320x240", help="comma-separated WxH image sizes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=5, help="passes of the stack over the recorded frames")
    ap.add_argument(
        "--against",
        metavar="PATH",
        help="another checkout of this repository (its wrappers/ code is imported and run): its default "
        "stack is timed in lockstep with this one on the same frames, and the outputs compared",
    )
    args = ap.parse_args(argv)
    for name, value in (("--steps", args.steps), ("--repeats", args.repeats)):
        if value < 1:
            ap.error(f"{name} must be a positive integer, got {value}")
    against = load_against(args.against) if args.against else None
    for size in args.sizes.split(","):
        try:
            w, h = (int(x) for x in size.lower().split("x"))
        except ValueError:
            ap.error(f"--sizes: {size!r} is not WxH (e.g. 160x120)")
        r = measure(w, h, args.steps, args.seed, args.repeats, against)
        print(
            f"{w}x{h}: perception {r['perception']:.3f} ms/frame (median of {args.repeats} x {args.steps}), "
            f"env step {r['env_step']:.3f} ms, perception/env = {r['perception'] / r['env_step']:.2f}, "
            f"wrapped env ~{1e3 / (r['perception'] + r['env_step']):.0f} steps/s; per-frame O_M "
            f"{r['per_frame']:.3f} ms (defaults / per-frame = {r['perception'] / r['per_frame']:.2f})"
        )
        if against is not None:
            print(
                f"    against {args.against}: {r['against']:.3f} ms/frame (this / against = "
                f"{r['perception'] / r['against']:.2f}, median of the frames' ratios {r['against_ratio']:.2f}); outputs "
                + ("equal on every frame" if r["against_equal"] else "DIFFER (not a speed-only change)")
            )
        for name in LAYERS:
            print(f"    {name:13s} {r[name]:.3f} ms")


if __name__ == "__main__":
    main()
