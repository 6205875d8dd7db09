"""Speed of SelfDiscover-v0: env steps per second, the render-only rate of the same scene, their ratio.

    python benchmarks/env_speed.py [--steps 300] [--repeats 5] [--width 160 --height 120]

One run prints, as medians over the repeats:
- env steps/s of ``SelfDiscover-v0`` driven by the naive motion (scene paper-1; the arm over the table
  in view, as in use);
- the render-only rate of the same scene: a second env is put into each recorded robot and object
  state of that run (not timed) and only the camera frame (render + stage composite) is timed, chunk
  by chunk interleaved with the stepping so both see the same machine load;
- their ratio (the issue's target: >= 0.75, i.e. everything but the render costs under a quarter);
- for reference, the render-only rate with table and floor drawn in every frame (what the env's
  once-per-episode stage cache saves);
- panda-gym's PandaPush-v3 with rgb_array rendering at the same size as a peer, when panda-gym is
  installed (otherwise it says so and skips it).
Targets on a two-core machine: >= 200 steps/s at 160x120, ratio >= 0.75, >= 8x PandaPush-v3.
The machine may be shared; read the medians as sizes.
"""

from __future__ import annotations

import argparse
import importlib.util
import time
from typing import Any

import numpy as np
from selfdisc_gym.agents.policies.naive import NaiveMotion

from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.objects import FLOOR_RGBA, TABLE_RGBA


def _record(width: int, height: int, steps: int, seed: int) -> tuple[list[np.ndarray], list[tuple]]:
    """Actions of the naive motion and the robot and object states they lead to (untimed)."""
    env = SelfDiscoverEnv(image_size=(width, height), scene="paper-1")
    obs, _ = env.reset(seed=seed)
    policy = NaiveMotion(seed=seed, dt=env.dt)
    c, robot = env.world.client, env.robot
    assert robot is not None
    actions, states = [], []
    for _ in range(steps):
        a = policy(obs)
        actions.append(a)
        obs, *_ = env.step(a)
        q, _ = robot.joint_state()
        states.append((q, [c.getBasePositionAndOrientation(u) for u in env.object_uids]))
    env.close()
    return actions, states


def _pose(viewer: SelfDiscoverEnv, q: Any, poses: list) -> None:
    """Put the viewer env's robot and objects into a recorded state (untimed)."""
    c, robot = viewer.world.client, viewer.robot
    assert robot is not None
    for j, qi in zip(robot.joints, q, strict=False):
        c.resetJointState(robot.uid, j, float(qi))
    for u, (p, o) in zip(viewer.object_uids, poses, strict=False):
        c.resetBasePositionAndOrientation(u, p, o)


def env_rate(width: int, height: int, steps: int, seed: int, chunk: int = 25) -> tuple[list[float], list[float]]:
    """Per chunk of ``chunk`` steps: (env steps/s, render-only frames/s over the same states).

    Two envs run side by side: one steps the recorded actions (timed per chunk); the other is put into
    each recorded state of that chunk (untimed) and renders it (timed). Interleaving the chunks keeps the
    two measurements under the same load on a shared machine.
    """
    actions, states = _record(width, height, steps, seed)
    stepper = SelfDiscoverEnv(image_size=(width, height), scene="paper-1")
    viewer = SelfDiscoverEnv(image_size=(width, height), scene="paper-1")
    stepper.reset(seed=seed)
    viewer.reset(seed=seed)
    step_rates, render_rates = [], []
    for k in range(0, steps - chunk + 1, chunk):
        t0 = time.perf_counter()
        for a in actions[k : k + chunk]:
            stepper.step(a)
        step_rates.append(chunk / (time.perf_counter() - t0))
        render_time = 0.0
        for q, poses in states[k : k + chunk]:
            _pose(viewer, q, poses)
            t0 = time.perf_counter()
            viewer.camera.render_raw()
            render_time += time.perf_counter() - t0
        render_rates.append(chunk / render_time)
    stepper.close()
    viewer.close()
    return step_rates, render_rates


def uncached_render_rate(width: int, height: int, steps: int, seed: int) -> float:
    """For reference: frames/s when table and floor are drawn in every frame (no stage cache)."""
    _, states = _record(width, height, steps, seed)
    viewer = SelfDiscoverEnv(image_size=(width, height), scene="paper-1")
    viewer.reset(seed=seed)
    c = viewer.world.client
    viewer.camera.background = None
    for uid, rgba in ((0, FLOOR_RGBA), (1, TABLE_RGBA)):  # the stage's two bodies, as build_stage makes them
        c.changeVisualShape(uid, -1, rgbaColor=list(rgba))
    times = []
    for q, poses in states:
        _pose(viewer, q, poses)
        t0 = time.perf_counter()
        viewer.camera.render_raw()
        times.append(time.perf_counter() - t0)
    viewer.close()
    return 1.0 / float(np.median(times))


def panda_rate(width: int, height: int, steps: int) -> float | None:
    """Steps/s of PandaPush-v3 with an rgb_array frame per step, or None without panda-gym."""
    if importlib.util.find_spec("panda_gym") is None:
        return None
    import gymnasium as gym
    import panda_gym  # noqa: F401

    env = gym.make("PandaPush-v3", render_mode="rgb_array", render_width=width, render_height=height)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        env.render()
        if term or trunc:
            env.reset()
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--width", type=int, default=160)
    parser.add_argument("--height", type=int, default=120)
    args = parser.parse_args()
    env_rate(args.width, args.height, 50, 0)  # warm-up
    step_rates, render_rates, ratios, per_repeat = [], [], [], []
    for r in range(args.repeats):
        s, f = env_rate(args.width, args.height, args.steps, r)
        step_rates += s
        render_rates += f
        ratios += [a / b for a, b in zip(s, f, strict=False)]
        per_repeat.append(float(np.median(s)))
    steps_s, render_s = float(np.median(step_rates)), float(np.median(render_rates))
    ratio = float(np.median(ratios))
    print(
        f"SelfDiscover-v0 {args.width}x{args.height}: {steps_s:.0f} steps/s (median over {len(step_rates)} chunks of 25"
        f" steps, {args.repeats} episodes of {args.steps}; per-episode medians {', '.join(f'{x:.0f}' for x in per_repeat)})"
    )
    print(f"render only, same scene and states: {render_s:.0f} frames/s")
    print(f"ratio env step / render only: {ratio:.2f} (median of the per-chunk ratios; target >= 0.75)")
    print(
        f"target >= 200 steps/s: {'met' if steps_s >= 200 else 'NOT met'}; ratio >= 0.75: {'met' if ratio >= 0.75 else 'NOT met'}"
    )
    print(
        f"for reference, render only with table and floor drawn every frame: "
        f"{uncached_render_rate(args.width, args.height, args.steps, 0):.0f} frames/s"
    )
    panda = panda_rate(args.width, args.height, args.steps)
    if panda is None:
        print("PandaPush-v3: skipped (panda-gym is not installed)")
    else:
        print(
            f"PandaPush-v3 rgb_array {args.width}x{args.height}: {panda:.1f} steps/s; SelfDiscover-v0 is {steps_s / panda:.1f}x"
        )


if __name__ == "__main__":
    main()
