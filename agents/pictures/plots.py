"""The evaluation's pictures in the style of the paper's Figs. 2-6 (matplotlib, Agg backend).

Fig. 2: P(B_M) against the true arm motion. Fig. 3: P(self) and P(usable) of one discovered object
over time, with P(T), the object's true contact and P(moving). Fig. 4: two moments of a discovery
(early, and when the push makes an object usable): signals, visual-field self-detection, the working
memory, each protoobject's P(out) and P(usable). Fig. 5: saliency, moving protoobjects, P(self) and
the self / out / unknown picture. Fig. 6: instants of the illusion scene. Policies: the share of usable
objects discovered by each step, one curve per policy (when more than one policy is evaluated).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from selfdisc_gym.agents.pictures.overlay import (  # noqa: E402
    MAGENTA,
    field_overlay,
    probability_image,
    protoobject_overlay,
)
from selfdisc_gym.agents.storage import save_figure  # noqa: E402


def _rate(record: Mapping[str, Any]) -> int:
    """Control steps per second of a run (its record's one-frame-a-second ``sample_every``)."""
    return int(record["sample_every"])


def _t(steps: Sequence[int], rate: int) -> np.ndarray:
    return np.asarray(steps, np.float64) / rate


def _arr(v: Sequence[float | None]) -> np.ndarray:
    return np.array([np.nan if x is None else x for x in v], np.float64)


def fig2_arm_moving(record: Mapping[str, Any], path: str) -> None:
    tr = record["traces"]
    t = _t(tr["step"], _rate(record))
    fig, ax = plt.subplots(figsize=(8, 2.6))
    ax.fill_between(t, 0, np.asarray(record["arm_moving"], float), step="mid", color="0.85", label="arm moving (truth)")
    ax.plot(t, _arr(tr["p_body_moving"]), color="tab:blue", lw=1.2, label="P(B_M)")
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("probability")
    ax.set_title(f"Arm moving from the skin's accelerometers (Eq. 1): {record['scene']}, seed {record['seed']}")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def pick_discovered(records: Sequence[Mapping[str, Any]]) -> tuple[Mapping[str, Any], Mapping[str, Any]] | None:
    """The first run with a discovery and its earliest-discovered object."""
    for r in records:
        found = [o for o in r["objects"] if o["discovered_step"] is not None]
        if found:
            return r, min(found, key=lambda o: o["discovered_step"])
    return None


def fig3_self_usable(record: Mapping[str, Any], obj: Mapping[str, Any] | None, path: str) -> None:
    tr = record["traces"]
    t = _t(tr["step"], _rate(record))
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 4.4), sharex=True)
    a1.plot(t, _arr(tr["p_body_moving"]), color="tab:blue", lw=1, label="P(B_M)")
    a1.plot(t, _arr(tr["p_touch"]), color="tab:red", lw=1, label="P(T)")
    if obj is not None:
        lbl = int(obj["label"])
        ot = tr["objects"][str(lbl)]
        contact = np.array([lbl in tc for tc in tr["touching"]], float)
        a1.fill_between(t, 0, contact, step="mid", color="tab:red", alpha=0.15, label="touching it (truth)")
        a1.plot(t, _arr(ot["p_moving"]), color="tab:green", lw=0.8, label="P(O_M) of it")
        a2.plot(t, _arr(ot["p_self"]), color=np.array(MAGENTA) / 255, lw=1.2, label="P(self)")
        a2.plot(t, _arr(ot["p_usable"]), color="tab:green", lw=1.5, label="P(usable)")
        if obj["discovered_step"] is not None:
            for a in (a1, a2):
                a.axvline(obj["discovered_step"] / _rate(record), color="k", ls=":", lw=1)
        title = f"{obj['name']} in {record['scene']}, seed {record['seed']}"
    else:
        title = f"no object discovered in {record['scene']}, seed {record['seed']}"
    a2.axhline(0.5, color="0.5", lw=0.6)
    for a in (a1, a2):
        a.set_ylim(-0.02, 1.02)
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="upper left", fontsize=7, ncol=4)
    a1.set_title(f"Self and usability of one object over time (Eqs. 3, 5): {title}", fontsize=9)
    a2.set_xlabel("time (s)")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def _nearest(frames: Sequence[Mapping[str, Any]], step: int) -> Mapping[str, Any]:
    return min(frames, key=lambda f: abs(f["step"] - step))


def _bars(ax: Any, frame: Mapping[str, Any]) -> None:
    pos = sorted(frame["protoobjects"], key=lambda p: p["slot"])
    x = np.arange(len(pos))
    ax.bar(x - 0.2, [1 - p["p_self"] for p in pos], 0.4, color="gold", label="P(out)")
    ax.bar(x + 0.2, [p["p_usable"] for p in pos], 0.4, color="tab:blue", label="P(usable)")
    ax.set_xticks(x, [str(p["slot"]) for p in pos])
    ax.set_ylim(0, 1)
    ax.set_xlabel("slot", fontsize=7)
    ax.legend(fontsize=6, loc="upper right")
    ax.tick_params(labelsize=6)


def _show(ax: Any, img: np.ndarray, title: str) -> None:
    ax.imshow(img, interpolation="nearest")
    ax.set_title(title, fontsize=8)
    ax.axis("off")


def fig4_discovery(record: Mapping[str, Any], frames: Sequence[Mapping[str, Any]], path: str) -> None:
    events = [e for e in record["events"] if e["event"] == "discovered"]
    moments = [("7 s after the start", _nearest(frames, 7 * _rate(record)))]
    if events:
        moments.append((f"step {events[0]['step']}: {events[0]['what']} usable", _nearest(frames, events[0]["step"])))
    tr = record["traces"]
    fig, axes = plt.subplots(len(moments), 4, figsize=(12, 2.6 * len(moments)), squeeze=False)
    for row, (title, f) in zip(axes, moments, strict=False):
        n = int(np.searchsorted(tr["step"], f["step"], side="right"))
        t = _t(tr["step"][:n], _rate(record))
        row[0].plot(t, _arr(tr["p_body_moving"][:n]), color="tab:blue", lw=1, label="P(B_M)")
        row[0].plot(t, _arr(tr["p_touch"][:n]), color="tab:red", lw=1, label="P(T)")
        row[0].set_ylim(-0.02, 1.02)
        row[0].legend(fontsize=6, loc="upper left")
        row[0].set_title(title, fontsize=8)
        row[0].tick_params(labelsize=6)
        _show(row[1], field_overlay(f["image"], f["pixel_self_visual"]), "visual field (no top-down)")
        _show(row[2], protoobject_overlay(f["image"], f["protoobjects"], scale=2), "working memory")
        _bars(row[3], f)
    fig.suptitle(
        f"Object discovery: {record['scene']}, seed {record['seed']} (magenta self, yellow outbody, green usable)",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def fig5_self_detection(record: Mapping[str, Any], frames: Sequence[Mapping[str, Any]], path: str) -> None:
    moving = [f for f in frames if f["arm_moving"]]
    f = moving[len(moving) // 2] if moving else frames[len(frames) // 2]
    moving_pos = [dict(p, p_usable=0.0, p_self=0.9 if p["p_moving"] > 0.5 else 0.1) for p in f["protoobjects"]]
    fig, axes = plt.subplots(1, 5, figsize=(14, 2.6))
    _show(axes[0], probability_image(f["saliency"]), "(a) saliency")
    _show(axes[1], protoobject_overlay(f["image"], moving_pos, scale=2), "(b) protoobjects moving (magenta)")
    _show(axes[2], probability_image(f["pixel_self_visual"]), "(c) P(self), visual field")
    _show(axes[3], field_overlay(f["image"], f["pixel_self_visual"]), "(d) self / out / unknown")
    _show(axes[4], field_overlay(f["image"], f["pixel_self"]), "(e) with top-down")
    fig.suptitle(
        f"Self-detection at step {f['step']} ({f['step'] / _rate(record):.1f} s), {record['scene']}, "
        f"seed {record['seed']}",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def fig6_illusion(record: Mapping[str, Any], frames: Sequence[Mapping[str, Any]], path: str) -> None:
    picks = [("start", frames[0])]
    touch = next((f for f in frames if f["p_touch"] > 0.5), None)
    if touch is not None:
        picks.append((f"first touch (step {touch['step']})", touch))
    truck = next((e for e in record["events"] if e["event"] == "discovered"), None)
    if truck is not None:
        picks.append((f"{truck['what']} usable (step {truck['step']})", _nearest(frames, truck["step"])))
    picks.append((f"end (step {frames[-1]['step']})", frames[-1]))
    fig, axes = plt.subplots(2, len(picks), figsize=(3.2 * len(picks), 5), squeeze=False)
    for j, (title, f) in enumerate(picks):
        _show(axes[0, j], field_overlay(f["image"], f["pixel_self"]), title)
        _show(axes[1, j], protoobject_overlay(f["image"], f["protoobjects"], scale=2), "working memory")
    fig.suptitle(
        f"Illusion scene, seed {record['seed']}: a printed sticker and a toy truck "
        "(magenta self, yellow outbody, green usable)",
        fontsize=9,
    )
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def discovery_curve(runs: Sequence[Mapping[str, Any]], steps: int) -> np.ndarray:
    """Share of the runs' usable objects discovered by each step 1..``steps`` (pooled over runs)."""
    found = [o["discovered_step"] for r in runs for o in r["objects"] if o["usable"]]
    if not found:
        return np.zeros(steps)
    hits = np.array([s for s in found if s is not None], dtype=np.int64)
    counts = np.bincount(np.clip(hits, 1, steps), minlength=steps + 1)[1:]
    return np.cumsum(counts) / len(found)


def fig_policies(by_policy: Mapping[str, Sequence[Mapping[str, Any]]], path: str) -> None:
    """Discovery curves of several policies on the same runs, with each one's false discoveries."""
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    for name, runs in by_policy.items():
        steps = max(int(r["n_steps"]) for r in runs)
        curve = discovery_curve(runs, steps)
        false = sum(len(r["false"]) for r in runs)
        ax.plot(_t(range(1, steps + 1), _rate(runs[0])), 100 * curve, label=f"{name} ({false} false)")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("usable objects discovered (%)")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title("discovery by policy, pooled over the evaluated runs")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def make_all(
    out_dir: str,
    records: Sequence[Mapping[str, Any]],
    snapshots: Mapping[str, Sequence[Mapping[str, Any]]],
    illusion: Sequence[Mapping[str, Any]],
    by_policy: Mapping[str, Sequence[Mapping[str, Any]]] | None = None,
) -> list[str]:
    """Write every figure into ``out_dir``; ``snapshots`` maps a run key to its frames; ``by_policy``
    (two or more policies) adds the discovery curves. Returns file names."""
    os.makedirs(out_dir, exist_ok=True)
    written = []
    if by_policy and len(by_policy) > 1:
        fig_policies(by_policy, os.path.join(out_dir, "policies_discovery.png"))
        written.append("policies_discovery.png")
    if records:
        fig2_arm_moving(records[0], os.path.join(out_dir, "fig2_arm_moving.png"))
        written.append("fig2_arm_moving.png")
        picked = pick_discovered(records)
        rec, obj = picked if picked is not None else (records[0], None)
        fig3_self_usable(rec, obj, os.path.join(out_dir, "fig3_self_usable.png"))
        written.append("fig3_self_usable.png")
        with_frames = [r for r in records if r["key"] in snapshots]
        # Fig. 4 prefers a run where one push made two objects usable (the paper's example)
        best = None
        for r in with_frames:
            steps = sorted(o["discovered_step"] for o in r["objects"] if o["discovered_step"] is not None)
            close = any(b - a <= 2 * _rate(r) for a, b in zip(steps, steps[1:], strict=False))
            score = (close, len(steps) > 0)
            if best is None or score > best[0]:
                best = (score, r)
        if best is not None:
            r = best[1]
            fig4_discovery(r, snapshots[r["key"]], os.path.join(out_dir, "fig4_discovery.png"))
            fig5_self_detection(
                with_frames[0], snapshots[with_frames[0]["key"]], os.path.join(out_dir, "fig5_self_detection.png")
            )
            written += ["fig4_discovery.png", "fig5_self_detection.png"]
    ill = [r for r in illusion if r["key"] in snapshots]
    if ill:
        fig6_illusion(ill[0], snapshots[ill[0]["key"]], os.path.join(out_dir, "fig6_illusion.png"))
        written.append("fig6_illusion.png")
    return written
