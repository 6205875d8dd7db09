"""Speed of SelfDiscover-v0: env steps per second, the render-only rate of the same scene, their ratio.

    python benchmarks/env_speed.py [--steps 300] [--repeats 5] [--width 160 --height 120]

One run prints, as medians over the repeats:
- env steps/s of ``SelfDiscover-v0`` driven by the naive motion (scene paper-1; the arm over the table
  in view, as in use);
- the render-only rate of the same scene: the recorded robot and object states of that run are put back
  one by one (not timed) and only the camera frame (render + stage composite) is timed;
- their ratio (the issue's target: >= 0.75, i.e. everything but the render costs under a quarter);
- panda-gym's PandaPush-v3 with rgb_array rendering at the same size as a peer, when panda-gym is
  installed (otherwise it says so and skips it).
Targets on a two-core machine: >= 200 steps/s at 160x120, ratio >= 0.75, >= 8x PandaPush-v3.
The machine may be shared; read the medians as sizes.
"""

from __future__ import annotations

import argparse
import importlib.util
import time

import numpy as np

from selfdisc_gym.agents.naive import NaiveMotion
from selfdisc_gym.env import SelfDiscoverEnv


def env_rate(width: int, height: int, steps: int, seed: int) -> tuple[float, float]:
    """(steps/s of the env, frames/s of the render alone over the same states)."""
    env = SelfDiscoverEnv(image_size=(width, height), scene="paper-1")
    obs, _ = env.reset(seed=seed)
    policy = NaiveMotion(seed=seed)
    actions = []
    for _ in range(steps):  # the actions of this repeat, computed outside the timed loop
        a = policy(obs)
        actions.append(a)
        obs, *_ = env.step(a)
    env.reset(seed=seed)
    c, robot = env.world.client, env.robot
    assert robot is not None
    states = []
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    elapsed = time.perf_counter() - t0
    env.reset(seed=seed)
    for a in actions:  # record the states (untimed)
        env.step(a)
        q, _ = robot.joint_state()
        states.append((q, [c.getBasePositionAndOrientation(u) for u in env.object_uids]))
    render_time = 0.0
    for q, poses in states:
        for j, qi in zip(robot.joints, q):
            c.resetJointState(robot.uid, j, float(qi))
        for u, (p, o) in zip(env.object_uids, poses):
            c.resetBasePositionAndOrientation(u, p, o)
        t0 = time.perf_counter()
        env.camera.render_raw()
        render_time += time.perf_counter() - t0
    env.close()
    return steps / elapsed, steps / render_time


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
    env_rate(args.width, args.height, 30, 0)  # warm-up
    step_rates, render_rates = [], []
    for r in range(args.repeats):
        s, f = env_rate(args.width, args.height, args.steps, r)
        step_rates.append(s)
        render_rates.append(f)
    steps_s, render_s = float(np.median(step_rates)), float(np.median(render_rates))
    print(f"SelfDiscover-v0 {args.width}x{args.height}: {steps_s:.0f} steps/s (median of {args.repeats} x {args.steps} steps;"
          f" runs {', '.join(f'{x:.0f}' for x in step_rates)})")
    print(f"render only, same scene and states: {render_s:.0f} frames/s (runs {', '.join(f'{x:.0f}' for x in render_rates)})")
    print(f"ratio env step / render only: {steps_s / render_s:.2f} (target >= 0.75)")
    print(f"target >= 200 steps/s: {'met' if steps_s >= 200 else 'NOT met'}")
    panda = panda_rate(args.width, args.height, args.steps)
    if panda is None:
        print("PandaPush-v3: skipped (panda-gym is not installed)")
    else:
        print(f"PandaPush-v3 rgb_array {args.width}x{args.height}: {panda:.1f} steps/s; SelfDiscover-v0 is {steps_s / panda:.1f}x")


if __name__ == "__main__":
    main()
