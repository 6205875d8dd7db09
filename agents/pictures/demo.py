"""``selfdisc demo``: one scene, a policy (``--policy``, default the naive motion), the perception stack; a
video and an account.

Writes ``OUT/demo.mp4`` (H.264, plays in a browser; ``--format gif`` for ``OUT/demo.gif``): camera |
visual-field self-detection | with top-down | working memory, each panel at twice the camera's
resolution (the GIF: at its resolution, ten frames a second), in the paper's colours, which a legend
under the panels names: self magenta, outbody yellow, unknown grey, usable green. ``OUT/summary.png``
(the frame of the first discovery and the traces of P(B_M), P(T) and every object's P(usable)) and
prints, as it happens, what was discovered and when, then a short account.

Example::

    selfdisc demo                       # paper-8 (two cubes side by side), seed 0, 30 s
    selfdisc demo --scene illusion --steps 600 --out out/illusion
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import cv2
import numpy as np
from selfdisc_gym.agents.evaluation.episode import run_episode, steps_per_second
from selfdisc_gym.agents.evaluation.metrics import DEFAULT, MetricsConfig
from selfdisc_gym.agents.pictures.overlay import GREEN, GREY, MAGENTA, WHITE, YELLOW
from selfdisc_gym.agents.pictures.video import VideoWriter, resolve_format
from selfdisc_gym.agents.storage import save_figure


def _seconds(step: int, rate: int) -> str:
    return f"{step / rate:5.1f} s"


def legend(width: int, scale: int = 2, config: MetricsConfig = DEFAULT) -> np.ndarray:
    """A strip (H, ``width``, 3) naming the overlay's colours and the thresholds that pick them."""
    entries = (
        (MAGENTA, f"self: P(self) > {config.self_threshold:g}"),
        (YELLOW, f"outbody: P(self) < {config.out_threshold:g}"),
        (GREY, "unknown: between"),
        (GREEN, f"usable: P(usable) > {config.usable_threshold:g}"),
    )
    height, box = 12 * scale, 7 * scale
    strip = np.zeros((height, width, 3), np.uint8)
    font, size = cv2.FONT_HERSHEY_SIMPLEX, 0.22 * scale
    x = 4 * scale
    for colour, text in entries:
        top = (height - box) // 2
        cv2.rectangle(strip, (x, top), (x + box - 1, top + box - 1), colour, -1)
        cv2.putText(strip, text, (x + box + 3 * scale, top + box - 1), font, size, WHITE, 1, cv2.LINE_AA)
        x += box + 6 * scale + cv2.getTextSize(text, font, size, 1)[0][0] + 8 * scale
    return strip


def with_legend(frame: np.ndarray, scale: int) -> np.ndarray:
    """``frame`` with the colour legend below it."""
    return np.concatenate([frame, legend(frame.shape[1], scale)], axis=0)


def run_demo(args: argparse.Namespace) -> int:
    """The demo of ``args`` (options: ``agents/cli/demo.py``): video, summary picture and account."""
    from selfdisc_gym.agents.evaluation import evaluate
    from selfdisc_gym.agents.pictures import overlay
    from selfdisc_gym.agents.policies import make_policy

    if args.steps < 1:
        raise ValueError(f"--steps: expected a positive number of steps, got {args.steps}")
    if args.seed < 0:
        raise ValueError(f"--seed: expected a seed >= 0, got {args.seed}")
    os.makedirs(args.out, exist_ok=True)
    ext, backend = resolve_format(args.format)
    gif = ext == "gif"
    stride = 3 if gif else 1  # a GIF at 10 frames a second stays a few MB
    scale = 1 if gif else 2  # the MP4's panels at twice the camera's resolution
    video_path = os.path.join(args.out, f"demo.{ext}")
    env = evaluate.make_env(args.steps)
    rate = steps_per_second(env)  # control steps per second
    writer = VideoWriter(video_path, backend, fps=rate / stride)
    policy = make_policy(args.policy, env, args.seed)
    state: dict[str, Any] = {"first_discovery": None, "last": None, "objects": None}
    print(
        f"selfdisc demo: scene {args.scene}, seed {args.seed}, {args.steps} steps "
        f"({args.steps / rate:.0f} s), policy {args.policy}"
    )

    def on_step(step: int, obs: Any, info: Any, events: list) -> None:
        per = info["perception"]
        if state["objects"] is None:
            state["objects"] = {int(o["label"]): o for o in info["objects"]}
        caption = (
            f"{args.scene}  t={step / rate:5.1f}s  P(B_M)={per['p_body_moving']:.2f}  "
            f"P(T)={per['p_touch']:.2f}  arm {'moving' if info['arm_moving'] else 'still'}"
        )
        for kind, lbl, pid in events:
            o = state["objects"].get(lbl)
            what = f"{o['name']} ({o['kind']})" if o else ("the robot" if lbl == 1 else "the background")
            word = "discovered" if kind == "discovered" else "FALSE discovery:"
            print(
                f"  {_seconds(step, rate)} (step {step:4d}): {word} {what}, protoobject #{pid} passed P(usable) > 0.5"
            )
        found = [e for e in events if e[0] == "discovered"]
        if step % stride == 0:
            writer.write(with_legend(overlay.frame_panel(obs["image"], per, caption, scale=scale), scale))
        if found and state["first_discovery"] is None:
            o = state["objects"].get(found[0][1], {"name": "?"})
            state["first_discovery"] = (
                f"first discovery: {o['name']} at {step / rate:.1f} s",
                overlay.frame_panel(obs["image"], per, caption, scale=2),
            )
        state["last"] = (step, obs, info)

    t0 = time.perf_counter()
    try:
        rec = run_episode(env, policy, args.scene, args.seed, args.steps, on_step=on_step)
    finally:
        env.close()
        writer.close()
    wall = time.perf_counter() - t0
    step, obs, info = state["last"]
    last_frame = overlay.frame_panel(obs["image"], info["perception"], f"end, step {step}", scale=2)
    summary_path = os.path.join(args.out, "summary.png")
    _summary(rec, state["first_discovery"], last_frame, summary_path)
    _account(rec, wall, video_path, summary_path, backend, writer.n)
    return 0


def _summary(rec: dict, first: tuple[str, np.ndarray] | None, last_frame: np.ndarray, path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tr = rec["traces"]
    rate = int(rec["sample_every"])  # control steps per second
    t = np.asarray(tr["step"], float) / rate
    frame = first[1] if first is not None else last_frame
    fig = plt.figure(figsize=(12, 6.5))
    ax0 = fig.add_axes((0.02, 0.42, 0.96, 0.55))
    ax0.imshow(frame, interpolation="nearest")
    ax0.axis("off")
    ax0.set_title(first[0] if first is not None else "end of the episode (nothing discovered)", fontsize=9)
    ax1 = fig.add_axes((0.06, 0.07, 0.9, 0.3))
    ax1.fill_between(t, 0, np.asarray(rec["arm_moving"], float), step="mid", color="0.9", label="arm moving (truth)")
    ax1.plot(t, [np.nan if v is None else v for v in tr["p_body_moving"]], lw=1, label="P(B_M)")
    ax1.plot(t, [np.nan if v is None else v for v in tr["p_touch"]], lw=1, color="tab:red", label="P(T)")
    for o in rec["objects"]:
        pu = [np.nan if v is None else v for v in tr["objects"][str(o["label"])]["p_usable"]]
        ax1.plot(t, pu, lw=1.5, ls="-" if o["usable"] else "--", label=f"P(usable) {o['name']}")
        if o["discovered_step"] is not None:
            ax1.axvline(o["discovered_step"] / rate, color="k", ls=":", lw=0.8)
    ax1.axhline(0.5, color="0.5", lw=0.5)
    ax1.set_ylim(-0.02, 1.02)
    ax1.set_xlabel("time (s)")
    ax1.legend(fontsize=7, ncol=4, loc="upper left")
    save_figure(fig, path, dpi=100)
    plt.close(fig)


def _account(rec: dict, wall: float, video: str, summary: str, backend: str, n_frames: int) -> None:
    from selfdisc_gym.agents.evaluation.metrics import confusion_rows

    print("\nWhat the robot found:")
    for o in rec["objects"]:
        pu = [v for v in rec["traces"]["objects"][str(o["label"])]["p_usable"] if v is not None]
        best = f"max P(usable) {max(pu):.2f}" if pu else "never attended"
        if o["usable"]:
            state = (
                f"discovered at {_seconds(o['discovered_step'], int(rec['sample_every'])).strip()} (step {o['discovered_step']})"
                if o["discovered_step"] is not None
                else f"not discovered ({best})"
            )
        else:
            state = "wrongly taken as usable" if o["falsely_usable"] else f"rightly not usable ({best})"
        print(f"  - {o['name']} ({o['kind']}): {state}")
    print(
        f"  {rec['discovered']} of {rec['usable_total']} usable objects discovered; "
        f"false discoveries: {', '.join(f['what'] for f in rec['false']) or 'none'}"
    )
    rows = confusion_rows(np.array(rec["levels"]["top_down"]["counts"]))
    es = [e for e in rec["E"]["top_down"] if e is not None]
    print(
        f"  self-detection with top-down: {rows['self']['self']:.1f} % of the robot's pixels found, "
        f"{rows['out']['out']:.1f} % of the rest rightly out, mean E {np.mean(es) if es else float('nan'):.3f}"
    )
    tm = rec["timing"]
    print(f"\n{rec['n_steps']} steps in {wall:.1f} s ({tm['steps_per_s']:.0f} steps/s)")
    print(f"video: {video} ({n_frames} frames, {backend}); summary: {summary}")
