"""SelfPerception on an environment that is not SelfDiscover-v0 and has no skin.

Gymnasium's Pendulum-v1 is wrapped with ``AddRenderObservation(render_only=False)`` so that its
observation is a dict ``{"state": [cos, sin, angular velocity], "pixels": RGB frame}``. Its own
renderer needs pygame, so ``OpenCVRender`` draws the same scene with OpenCV instead (the rod, its
pivot, and a still coloured box beside it as something that is not the body). The perception
wrapper reads the rendered frame (downscaled to 160x120 by a callable sensor) as its camera and the
pendulum's angular velocity as its motion signal (the CUSUM detector of Eq. 1 runs on it instead of on
skin accelerometers); with no force / proximity sensor there is no touch, and with no end-effector
pixel there is no line prior. The pendulum's rod is the "body": it should become self while it swings.

    python examples/reuse_pendulum.py [--steps 300]
"""

from __future__ import annotations

import argparse
from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium.wrappers import AddRenderObservation
from selfdisc_gym.wrappers import SelfPerception


class OpenCVRender(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """``render()`` for Pendulum-v1 drawn with OpenCV (RGB, 120x160), no pygame needed."""

    def __init__(self, env: gym.Env) -> None:
        gym.utils.RecordConstructorArgs.__init__(self)
        super().__init__(env)

    def render(self) -> np.ndarray:  # type: ignore[override, unused-ignore]  # gymnasium < 1.3 types it a TypeVar
        theta = float(self.env.unwrapped.state[0])  # type: ignore[attr-defined]  # Pendulum-v1's state
        img = np.full((120, 160, 3), (200, 190, 170), np.uint8)
        cv2.rectangle(img, (120, 80), (145, 105), (40, 120, 200), -1)  # a still box: not the body
        tip = (int(80 + 45 * np.sin(theta)), int(60 - 45 * np.cos(theta)))
        cv2.line(img, (80, 60), tip, (200, 70, 50), 9)
        cv2.circle(img, (80, 60), 4, (30, 30, 30), -1)
        return img


def small_frame(obs: dict) -> np.ndarray:
    """The rendered frame at 160x120, as the perception's camera."""
    img = np.ascontiguousarray(obs["pixels"])
    return img if img.shape[:2] == (120, 160) else cv2.resize(img, (160, 120), interpolation=cv2.INTER_AREA)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    env: gym.Env[Any, Any] = AddRenderObservation(
        OpenCVRender(gym.make("Pendulum-v1", render_mode="rgb_array")), render_only=False
    )
    env = SelfPerception(env, sensors={"image": small_frame, "motion": lambda o: o["state"][2:3]})
    obs, info = env.reset(seed=args.seed)
    rng = np.random.default_rng(args.seed)
    action = np.zeros(1, np.float32)
    for step in range(1, args.steps + 1):
        if step % 40 == 0:  # push for a while, then let it swing or rest
            action = rng.uniform(-2.0, 2.0, 1).astype(np.float32) * (step % 120 != 0)
        obs, reward, terminated, truncated, info = env.step(action)
        if step % 50 == 0:
            p = info["perception"]
            frame = small_frame(obs)
            rod = (frame[..., 0] > 180) & (frame[..., 1] < 100)  # the red rod
            on_rod = float(p["pixel_self_visual"][rod].mean()) if rod.any() else float("nan")
            print(
                f"step {step:4d}  P(B_M)={p['p_body_moving']:.2f}  mean P(self) on the rod={on_rod:.2f} "
                f"elsewhere={float(p['pixel_self_visual'][~rod].mean()):.2f}  protoobjects="
                f"{[(po['id'], round(po['p_self'], 2)) for po in p['protoobjects']]}  "
                f"intrinsic={info['intrinsic_reward']:.4f}"
            )
        if terminated or truncated:
            obs, info = env.reset()
    env.close()


if __name__ == "__main__":
    main()
