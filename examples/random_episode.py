"""One episode of SelfDiscover-v0 with the naive (or random) motion: a contact sheet and the skin signals.

    python examples/random_episode.py --scene paper-8 --steps 300 --out out/episode

Writes ``contact_sheet.png`` (every 30th camera frame, the end effector's pixel marked, and the ground
truth segmentation beside each) and ``skin.png`` (accelerometer magnitude, force and proximity of the
skin cells over time, with the frames where the arm moved and where it touched an object).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
from selfdisc_gym.agents.policies.naive import NaiveMotion, RandomMotion

import selfdisc_gym  # noqa: F401


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="paper-8")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--random", action="store_true", help="uniform random actions instead of the naive motion")
    parser.add_argument("--out", type=Path, default=Path("out/episode"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    env = gym.make("SelfDiscover-v0", scene=args.scene)
    policy = RandomMotion(args.seed) if args.random else NaiveMotion(args.seed, dt=env.get_wrapper_attr("dt"))
    obs, info = env.reset(seed=args.seed)
    tiles, accel, force, prox, moving, touching = [], [], [], [], [], []
    for t in range(args.steps):
        obs, _, terminated, truncated, info = env.step(policy(obs))
        accel.append(np.linalg.norm(obs["accel"], axis=1))
        force.append(obs["force"])
        prox.append(obs["proximity"])
        moving.append(info["arm_moving"])
        touching.append(bool(info["touching"]))
        if t % 30 == 0:
            img = obs["image"].copy()
            u, v = np.round(obs["ee_uv"]).astype(int)
            if 0 <= u < img.shape[1] and 0 <= v < img.shape[0]:
                img[max(v - 2, 0) : v + 3, max(u - 2, 0) : u + 3] = (255, 0, 255)
            seg = (info["seg"] * 60 % 256).astype(np.uint8)
            tiles.append(np.concatenate([img, np.stack([seg] * 3, axis=-1)], axis=1))
        if terminated or truncated:
            break
    env.close()
    cols = 2
    while len(tiles) % cols:
        tiles.append(np.zeros_like(tiles[0]))
    sheet = np.concatenate([np.concatenate(tiles[i : i + cols], axis=1) for i in range(0, len(tiles), cols)], axis=0)
    iio.imwrite(args.out / "contact_sheet.png", sheet)

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    time = np.arange(len(accel)) / 30.0
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for ax, data, label in zip(axes, (accel, force, prox), ("|accel| (m/s^2)", "force (N)", "proximity"), strict=False):
        ax.plot(time, np.array(data), lw=0.6)
        ax.set_ylabel(label)
        ax.fill_between(time, 0, 1, where=np.array(moving), transform=ax.get_xaxis_transform(), color="0.9")
        ax.fill_between(time, 0, 1, where=np.array(touching), transform=ax.get_xaxis_transform(), color="g", alpha=0.2)
    axes[-1].set_xlabel("time (s); grey: arm moving, green: touching an object")
    fig.tight_layout()
    fig.savefig(args.out / "skin.png", dpi=100)
    print(f"wrote {args.out / 'contact_sheet.png'} and {args.out / 'skin.png'}")


if __name__ == "__main__":
    main()
