"""Perception speed: median CPU milliseconds per frame of the whole stack and of each layer.

Runs SelfDiscover-v0 (with its depth image, as the evaluation does) with the naive motion at 160x120
and 320x240, records the observations, then feeds them through ``PerceptionStack`` (the math of
``SelfPerception`` without the Gymnasium adapter) and prints, per image size, the median CPU time
(``time.thread_time``, so other processes' load moves it little) per frame of the whole stack and of each
layer beside the env's own median step measured in the same run, and their ratio; and, as a reference
measured in the same run on the same frames, the stack with the paper's per-frame O_M
(``InteractionConfig(enabled=False)``). Target: at most 1.0 ms per frame at 160x120, at most 0.45x the env.

``--against PATH`` measures a change: PATH is another checkout of this repository (for example
``git worktree add ../ref v0.14``), whose ``wrappers`` package is imported (its code runs) and whose
default stack steps in lockstep with this one on every frame, so both see the same load (``step_stack``
adapts to older ``step`` signatures: five signals in 0.1, the depth image from 0.14); the script prints
both medians, their ratio and the median of the per-frame ratios, and whether every output of every frame
is equal (a speed-only change must keep them equal).

``--startup`` reports what a process pays before its first frame: the kernels compiled (numba, in a
fresh cache folder) and then, in a second process, loaded from that cache.

``--record-digests FILE`` writes the digests of one episode's observations and percepts (paper-8, seed
0, ``--steps`` frames; of the ``--against`` stack when given) for tests/wrappers/test_equal_outputs.py.

    python benchmarks/perception_speed.py [--steps 300] [--repeats 5] [--sizes 160x120,320x240] [--scenes paper-1]
        [--against PATH] [--startup] [--record-digests FILE]

Timings on a shared machine are noisy; the script reports medians.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import importlib.util
import inspect
import json
import os
import re
import subprocess
import sys
import tempfile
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


#: the observations a stack's ``step`` reads, in its positional order (``depth`` is passed by name)
SIGNALS = ("image", "accel", "force", "proximity", "ee_uv", "arm_uv")


def record_frames(
    width: int, height: int, steps: int, seed: int, scene: str = "paper-1"
) -> tuple[list[dict[str, Any]], list[float]]:
    """The observations of one naive-motion episode (``steps`` + 1 frames, depth on) and the env's CPU
    seconds per step (``time.thread_time``)."""
    env = gym.make("SelfDiscover-v0", image_size=(width, height), depth=True)
    policy = NaiveMotion(seed=seed, dt=env.get_wrapper_attr("dt"))
    obs, _ = env.reset(seed=seed, options={"scene": scene})
    frames, env_times = [obs], []
    for _ in range(steps):
        action = policy(obs)
        t0 = time.thread_time()
        obs, *_ = env.step(action)
        env_times.append(time.thread_time() - t0)
        frames.append(obs)
    env.close()
    return frames, env_times


_FORMS: dict[Any, tuple[int, bool]] = {}


def _step_form(kind: Any) -> tuple[int, bool]:
    """How many of ``SIGNALS`` a stack class's ``step`` takes by position (0.1's took five: no ``arm_uv``),
    and whether it takes ``depth`` (0.14 on)."""
    if kind not in _FORMS:
        params = list(inspect.signature(kind.step).parameters.values())[1:]  # without self
        positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.name != "depth"]
        _FORMS[kind] = min(len(positional), len(SIGNALS)), any(p.name == "depth" for p in params)
    return _FORMS[kind]


def step_stack(stack: Any, obs: dict[str, Any]) -> Any:
    """One frame through a stack of any version (the adapter of ``_step_form``)."""
    n, deep = _step_form(type(stack))
    args = [obs[k] for k in SIGNALS[:n]]
    return stack.step(*args, depth=obs["depth"]) if deep else stack.step(*args)


#: percept fields added after 0.14: a digest to compare with an older stack's leaves them out
NEWER_FIELDS = ("learned_usable",)


def digest(x: Any) -> str:
    """SHA-256 (16 hex digits) of a percept's fields (but ``timings`` and `NEWER_FIELDS`) or of an
    observation (arrays: dtype, shape and bytes)."""
    h = hashlib.sha256()
    if dataclasses.is_dataclass(x):
        x = {f.name: getattr(x, f.name) for f in dataclasses.fields(x) if f.name not in ("timings", *NEWER_FIELDS)}
    for key in sorted(x):
        for a in x[key] if isinstance(x[key], list) else [x[key]]:
            a = np.ascontiguousarray(a)
            h.update(f"{key}:{a.dtype.str}:{a.shape}".encode())
            h.update(a.tobytes())
    return h.hexdigest()[:16]


def version_of(root: str | None) -> str:
    """The version a checkout's pyproject.toml declares (this one's without ``root``)."""
    text = (Path(root) if root else Path(__file__).resolve().parents[1]).joinpath("pyproject.toml").read_text()
    found = re.search(r'^version = "([^"]+)"', text, re.MULTILINE)
    return found.group(1) if found else "unknown"


def record_digests(path: str, stacks: ModuleType, steps: int, seed: int, scene: str, version: str) -> None:
    """Write the digests of an episode's observations and of a stack's percepts (``stacks``: a ``wrappers``
    package) to the JSON file ``path``: the record that tests/wrappers/test_equal_outputs.py replays."""
    frames, _ = record_frames(160, 120, steps, seed, scene)
    stack = stacks.PerceptionStack((120, 160), frames[0]["accel"].size, stacks.PerceptionConfig())
    outputs = [digest(step_stack(stack, o)) for o in frames]
    record = {"scene": scene, "seed": seed, "steps": steps, "size": [160, 120], "stack": version}
    record |= {"observations": [digest(o) for o in frames], "percepts": outputs}
    Path(path).write_text(json.dumps(record, indent=1) + "\n")


STARTUP = """
import time
import numpy as np
from selfdisc_gym.wrappers import PerceptionStack
rng = np.random.default_rng(0)
stack = PerceptionStack((120, 160), 99)
t0 = time.process_time()
for _ in range(3):
    stack.step(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), rng.normal(size=99), np.zeros(33),
               np.zeros(33), np.array([80.0, 60.0]), np.array([[10.0, 110.0], [80.0, 60.0]]),
               depth=np.full((120, 160), 1.0, np.float32))
print(time.process_time() - t0)
"""


def startup() -> tuple[float, float]:
    """CPU seconds of a new process's first three frames: with a fresh kernel cache (compiling), then again
    (loading the cache the first wrote)."""
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        runs = [subprocess.run([sys.executable, "-c", STARTUP], env=env, capture_output=True, text=True, check=True)]
        runs.append(
            subprocess.run([sys.executable, "-c", STARTUP], env=env, capture_output=True, text=True, check=True)
        )
    return float(runs[0].stdout.split()[-1]), float(runs[1].stdout.split()[-1])


def measure(
    width: int,
    height: int,
    steps: int,
    seed: int,
    repeats: int,
    against: ModuleType | None = None,
    scenes: tuple[str, ...] = ("paper-1",),
) -> dict[str, float]:
    """Medians (ms) of every configuration over the frames of one naive-motion episode per scene (each
    stack starts fresh on each scene), the frames compared with ``against``'s percepts on the first pass."""
    episodes = [record_frames(width, height, steps, seed, scene) for scene in scenes]
    env_times = [t for _, times in episodes for t in times]
    # the defaults, and the per-frame O_M as a reference, stepped in lockstep so both see the same load
    default = PerceptionConfig()
    per_frame = replace(default, interaction=replace(default.interaction, enabled=False))
    layers: dict[str, list[float]] = {name: [] for name in LAYERS}
    configs: list[tuple[Any, Any]] = [(PerceptionStack, default), (PerceptionStack, per_frame)]
    if against is not None:
        configs.append((against.PerceptionStack, against.PerceptionConfig()))
    times: list[list[float]] = [[] for _ in configs]  # per configuration, seconds per frame
    equal, compared = True, 0
    for r in range(repeats):  # fresh beliefs each pass; the first frame (no history) is left out
        for frames, _ in episodes:
            stacks = [kind((height, width), frames[0]["accel"].size, config) for kind, config in configs]
            for n, o in enumerate(frames):
                # the stacks step in lockstep on each frame, in an order that turns each frame, so that
                # every configuration sees the same load and none always runs first on a fresh frame
                percepts: list[Any] = [None] * len(stacks)
                for k in np.roll(np.arange(len(stacks)), n):
                    t0 = time.thread_time()
                    percepts[k] = step_stack(stacks[k], o)
                    if n:
                        times[k].append(time.thread_time() - t0)
                if n:
                    for name in LAYERS:
                        layers[name].append(percepts[0].timings[name])
                if r == 0 and against is not None:
                    equal = equal and same_percept(percepts[0], percepts[2])
                    compared += 1
    out = {
        "env_step": float(np.median(env_times)) * 1e3,
        "perception": float(np.median(times[0])) * 1e3,
        "per_frame": float(np.median(times[1])) * 1e3,
    }
    if against is not None:
        out["against"] = float(np.median(times[2])) * 1e3
        out["against_ratio"] = float(np.median(np.asarray(times[0]) / np.asarray(times[2])))
        out["against_equal"] = float(equal)
        out["compared"] = float(compared)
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
    ap.add_argument(
        "--scenes", default="paper-1", help="comma-separated scenes, one naive-motion episode each (default paper-1)"
    )
    ap.add_argument("--startup", action="store_true", help="time the kernels' compilation and their cache")
    ap.add_argument("--record-digests", metavar="FILE", help="write an episode's observation and percept digests")
    args = ap.parse_args(argv)
    for name, value in (("--steps", args.steps), ("--repeats", args.repeats)):
        if value < 1:
            ap.error(f"{name} must be a positive integer, got {value}")
    against = load_against(args.against) if args.against else None
    if args.record_digests:
        stacks = against or importlib.import_module("selfdisc_gym.wrappers")
        record_digests(args.record_digests, stacks, args.steps, args.seed, "paper-8", version_of(args.against))
        print(f"wrote {args.record_digests}: {args.steps + 1} frames of paper-8, seed {args.seed}")
        return
    if args.startup:
        compiled, cached = startup()
        print(f"startup: first frame {compiled:.2f} s of CPU compiling the kernels, {cached:.2f} s from the cache")
    for size in args.sizes.split(","):
        try:
            w, h = (int(x) for x in size.lower().split("x"))
        except ValueError:
            ap.error(f"--sizes: {size!r} is not WxH (e.g. 160x120)")
        r = measure(w, h, args.steps, args.seed, args.repeats, against, tuple(args.scenes.split(",")))
        print(
            f"{w}x{h}: perception {r['perception']:.3f} ms/frame (median of {args.repeats} x {args.steps} x {args.scenes}), "
            f"env step {r['env_step']:.3f} ms, perception/env = {r['perception'] / r['env_step']:.2f}, "
            f"wrapped env ~{1e3 / (r['perception'] + r['env_step']):.0f} steps/s; per-frame O_M "
            f"{r['per_frame']:.3f} ms (defaults / per-frame = {r['perception'] / r['per_frame']:.2f})"
        )
        if against is not None:
            print(
                f"    against {args.against}: {r['against']:.3f} ms/frame (this / against = "
                f"{r['perception'] / r['against']:.2f}, median of the frames' ratios {r['against_ratio']:.2f}); outputs "
                + (
                    f"equal on every frame ({r['compared']:.0f})"
                    if r["against_equal"]
                    else "DIFFER (not a speed-only change)"
                )
            )
        for name in LAYERS:
            print(f"    {name:13s} {r[name]:.3f} ms")


if __name__ == "__main__":
    main()
