"""One scored episode: the naive (or any) policy drives the wrapped env; every step is scored.

``EpisodeScorer`` accumulates, per step, only what the evaluation reports: the confusion counts of
the three levels (all frames, and the one-frame-per-second subset the paper used: every
``sample_every``-th step), E per frame with the arm's true motion, discovery events, and the short
traces the Fig. 2 / Fig. 3 plots need. ``Snapshots`` keeps the raw arrays of a few frames (one per
second and the discovery moments) of the runs that make the pictures; nothing is drawn per step.
"""

from __future__ import annotations

import io
import time
import zipfile
import zlib
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from selfdisc_gym.agents.evaluation.metrics import (
    DEFAULT,
    LEVELS,
    DiscoveryTracker,
    MetricsConfig,
    PersistenceTracker,
    classify,
    confusion_counts,
    matching_e,
    object_traces_step,
    protoobject_prediction,
    usable_map,
)
from selfdisc_gym.agents.policies.controllers import control_period
from selfdisc_gym.agents.policies.oracle import reads_ground_truth
from selfdisc_gym.agents.storage import write_npz

from selfdisc_gym.files import read_bytes

#: an extension level: the protoobject level with unattended pixels filled from the top-down map
FILLED = "protoobject_filled"
SCORED = (*LEVELS, FILLED)


def steps_per_second(env: Any) -> int:
    """Control steps per second of ``env`` (1 / its ``dt``): one frame a second is every this many steps
    (section V-D samples one image a second; 30 for the registered env)."""
    return max(1, round(1.0 / control_period(env)))


def _round(x: float | None, nd: int = 4) -> float | None:
    return None if x is None or not np.isfinite(x) else round(float(x), nd)


class EpisodeScorer:
    """Per-step scoring of one episode against ``info`` ground truth (see ``metrics``)."""

    def __init__(
        self,
        objects: Sequence[Mapping[str, Any]],
        config: MetricsConfig = DEFAULT,
        *,
        sample_every: int,
    ) -> None:
        if sample_every < 1:
            raise ValueError(f"sample_every: expected a positive number of steps, got {sample_every}")
        self.config = config
        self.sample_every = sample_every
        self.objects = [dict(o) for o in objects]
        self.discovery = DiscoveryTracker(self.objects, config)
        self.persistence = PersistenceTracker(config)
        self.counts = {lvl: np.zeros((2, 3), np.int64) for lvl in SCORED}
        self.counts_1hz = {lvl: np.zeros((2, 3), np.int64) for lvl in SCORED}
        self.true_totals = np.zeros(2, np.int64)  # true self / out pixels over all frames
        self.e: dict[str, list[float | None]] = {"visual_field": [], "top_down": []}
        self.steps: list[int] = []
        self.arm_moving: list[bool] = []
        self.p_body_moving: list[float] = []
        self.p_touch: list[float] = []
        self.touching: list[list[int]] = []
        self.labels = [int(o["label"]) for o in self.objects]
        self.object_traces: dict[int, list[tuple[float, float, float]]] = {lbl: [] for lbl in self.labels}
        self.events: list[dict[str, Any]] = []

    def update(self, step: int, info: Mapping[str, Any]) -> list[tuple[str, int, int]]:
        """Score one step's ``info``; return the new discovery events."""
        seg = np.asarray(info["seg"])
        perception = info["perception"]
        true_self = seg == self.config.robot_label
        preds = {
            "visual_field": classify(perception["pixel_self_visual"], self.config),
            "top_down": classify(perception["pixel_self"], self.config),
            "protoobject": protoobject_prediction(perception["protoobjects"], seg.shape, self.config),
        }
        preds[FILLED] = np.where(preds["protoobject"] >= 0, preds["protoobject"], preds["top_down"])
        sampled = step % self.sample_every == 0
        for lvl, pred in preds.items():
            c = confusion_counts(pred, true_self)
            self.counts[lvl] += c
            if sampled:
                self.counts_1hz[lvl] += c
            if lvl in self.e:
                self.e[lvl].append(matching_e(c))
        n_self = int(true_self.sum())
        self.true_totals += (n_self, true_self.size - n_self)
        self.steps.append(step)
        self.arm_moving.append(bool(info["arm_moving"]))
        self.p_body_moving.append(float(perception["p_body_moving"]))
        self.p_touch.append(float(perception["p_touch"]))
        self.touching.append([int(t) for t in info.get("touching", [])])
        for lbl, row in object_traces_step(perception["protoobjects"], seg, self.labels).items():
            self.object_traces[lbl].append(row)
        events = self.discovery.update(step, perception["protoobjects"], seg)
        usable, attended = usable_map(perception["protoobjects"], seg.shape, perception["pixel_self"])
        self.persistence.update(seg, usable, attended, self.discovery.discovered, step)
        for kind, lbl, pid in events:
            self.events.append(
                {"step": step, "event": kind, "label": lbl, "what": self.discovery.describe(lbl), "protoobject_id": pid}
            )
        return events

    def result(self) -> dict[str, Any]:
        """The JSON-ready record of the episode."""
        d = self.discovery
        objects = []
        for o in self.objects:
            lbl = int(o["label"])
            found = d.discovered.get(lbl)
            objects.append(
                {
                    **{k: o[k] for k in ("label", "name", "kind", "usable")},
                    "discovered_step": None if found is None else found[0],
                    "falsely_usable": lbl in d.false,
                }
            )
        sampled = [i for i, s in enumerate(self.steps) if s % self.sample_every == 0]
        return {
            "n_steps": len(self.steps),
            "sample_every": self.sample_every,
            "levels": {
                lvl: {"counts": self.counts[lvl].tolist(), "counts_1hz": self.counts_1hz[lvl].tolist()}
                for lvl in SCORED
            },
            "true_pixels": {"self": int(self.true_totals[0]), "out": int(self.true_totals[1])},
            "E": {lvl: [_round(x) for x in v] for lvl, v in self.e.items()},
            "sampled_index": sampled,
            "arm_moving": self.arm_moving,
            "objects": objects,
            "usable_total": len(d.usable),
            "discovered": len(d.discovered),
            "false": [
                {"label": lbl, "what": d.describe(lbl), "step": s, "protoobject_id": pid}
                for lbl, (s, pid) in sorted(d.false.items())
            ],
            "false_protoobjects": len(d.false_ids),
            "steps_to_all": d.steps_to_all,
            "persistence": {"frames": self.persistence.frames, "read": self.persistence.read},
            "events": self.events,
            "traces": {
                "step": self.steps,
                "p_body_moving": [_round(x) for x in self.p_body_moving],
                "p_touch": [_round(x) for x in self.p_touch],
                "touching": self.touching,
                "objects": {
                    str(lbl): {
                        k: [_round(r[i]) for r in rows] for i, k in enumerate(("p_self", "p_usable", "p_moving"))
                    }
                    for lbl, rows in self.object_traces.items()
                },
            },
        }


class Snapshots:
    """Raw arrays of selected frames (every ``every``-th step and event steps) for the pictures."""

    def __init__(self, every: int) -> None:
        self.every = every
        self.frames: list[dict[str, Any]] = []

    def maybe_add(self, step: int, obs: Mapping[str, Any], info: Mapping[str, Any], event: bool) -> None:
        if step % self.every != 0 and not event:
            return
        per = info["perception"]
        self.frames.append(
            {
                "step": step,
                "image": np.array(obs["image"], np.uint8),
                "pixel_self": np.asarray(per["pixel_self"], np.float16),
                "pixel_self_visual": np.asarray(per["pixel_self_visual"], np.float16),
                "saliency": np.asarray(per.get("saliency", np.zeros_like(per["pixel_self"])), np.float16),
                "protoobjects": [
                    {
                        "slot": int(p["slot"]),
                        "id": int(p["id"]),
                        "mask": np.array(p["mask"], bool),
                        "p_self": float(p["p_self"]),
                        "p_usable": float(p["p_usable"]),
                        "p_moving": float(p["p_moving"]),
                        "bbox": tuple(float(v) for v in p["bbox"]),
                    }
                    for p in per["protoobjects"]
                ],
                "p_body_moving": float(per["p_body_moving"]),
                "p_touch": float(per["p_touch"]),
                "arm_moving": bool(info["arm_moving"]),
                "touching": [int(t) for t in info.get("touching", [])],
                "event": bool(event),
            }
        )

    def save(self, path: str) -> None:
        """One compressed .npz; masks packed per frame, padded to the largest memory."""
        if not self.frames:
            return
        k = max(1, max(len(f["protoobjects"]) for f in self.frames))
        h, w = self.frames[0]["image"].shape[:2]
        n = len(self.frames)
        masks = np.zeros((n, k, h, w), bool)
        table = np.full((n, k, 10), np.nan, np.float32)  # slot, id, p_self, p_usable, p_moving, bbox x y w h, valid
        for i, f in enumerate(self.frames):
            for j, p in enumerate(f["protoobjects"]):
                if np.size(p["mask"]):
                    masks[i, j] = p["mask"]
                table[i, j] = (p["slot"], p["id"], p["p_self"], p["p_usable"], p["p_moving"], *p["bbox"], 1.0)
        write_npz(
            path,
            step=np.array([f["step"] for f in self.frames]),
            image=np.stack([f["image"] for f in self.frames]),
            pixel_self=np.stack([f["pixel_self"] for f in self.frames]),
            pixel_self_visual=np.stack([f["pixel_self_visual"] for f in self.frames]),
            saliency=np.stack([f["saliency"] for f in self.frames]),
            masks=np.packbits(masks, axis=-1),
            width=np.array(w),
            table=table,
            scalars=np.array(
                [[f["p_body_moving"], f["p_touch"], f["arm_moving"], f["event"]] for f in self.frames], np.float32
            ),
        )


#: Largest ``.frames.npz`` read, on disk and in all its arrays (a 900-step run's is about 2 MB and 7 MB).
MAX_FRAMES_BYTES = 64 << 20
#: The arrays of a ``.frames.npz`` (`Snapshots.save`): name -> (dtype kinds, dimensions).
FRAME_ARRAYS = {
    "step": ("iu", 1),
    "image": ("u", 4),
    "pixel_self": ("f", 3),
    "pixel_self_visual": ("f", 3),
    "saliency": ("f", 3),
    "masks": ("u", 4),
    "width": ("iu", 0),
    "table": ("f", 3),
    "scalars": ("f", 2),
}


def _frame_arrays(path: str) -> dict[str, np.ndarray]:
    """The arrays of the ``.frames.npz`` at ``path``, each checked against its declared size before it is
    read (a regular file of at most `MAX_FRAMES_BYTES`, as many again uncompressed)."""
    raw = read_bytes(path, MAX_FRAMES_BYTES, path)
    arrays: dict[str, np.ndarray] = {}
    try:
        with zipfile.ZipFile(io.BytesIO(raw)) as archive:
            members = {info.filename: info for info in archive.infolist()}
            missing = [f"{n}.npy" for n in FRAME_ARRAYS if f"{n}.npy" not in members]
            if missing:
                raise ValueError(f"{path}: {missing} missing")
            declared = sum(members[f"{n}.npy"].file_size for n in FRAME_ARRAYS)
            if declared > MAX_FRAMES_BYTES:
                raise ValueError(f"{path}: declares {declared} bytes of arrays, at most {MAX_FRAMES_BYTES}")
            for name, (kinds, ndim) in FRAME_ARRAYS.items():
                info = members[f"{name}.npy"]
                if info.flag_bits & 0x1 or info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                    raise ValueError(f"{path}: {name} is encrypted or compressed with method {info.compress_type}")
                stream = io.BytesIO(archive.read(info))
                version = np.lib.format.read_magic(stream)
                header = (
                    np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                )
                shape, fortran, dtype = header(stream)
                size = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
                if dtype.kind not in kinds or len(shape) != ndim or fortran:
                    kind = {"iu": "integers", "u": "unsigned integers", "f": "floats"}[kinds]
                    raise ValueError(f"{path}: {name} is {dtype} of shape {shape}, expected a {ndim}-d array of {kind}")
                if size != len(stream.getbuffer()) - stream.tell():
                    raise ValueError(
                        f"{path}: {name} declares {size} bytes, holds {len(stream.getbuffer()) - stream.tell()}"
                    )
                arrays[name] = np.frombuffer(stream.getbuffer()[stream.tell() :], dtype).reshape(shape).copy()
    except (zipfile.BadZipFile, EOFError, OSError, zlib.error, NotImplementedError, RuntimeError) as error:
        raise ValueError(f"{path}: {type(error).__name__}: {_first_line(error)}") from None
    except ValueError as error:
        raise ValueError(str(error) if str(error).startswith(path) else f"{path}: {_first_line(error)}") from None
    return arrays


def _first_line(error: BaseException) -> str:
    return str(error).strip().splitlines()[0] if str(error).strip() else "unreadable"


def load_snapshots(path: str, max_step: int | None = None) -> list[dict[str, Any]]:
    """The frames saved by ``Snapshots.save``, in the same dict layout as ``info['perception']``.

    Raises:
        ValueError: naming ``path``: not a whole frames file, an array of another kind or size than
            declared, arrays of different frame counts or image sizes, or a step outside
            ``1..max_step`` (when given).
    """
    z = _frame_arrays(path)
    n = len(z["step"])
    h, w = z["image"].shape[1:3]
    k = z["table"].shape[1]
    shapes = {
        "image": (n, h, w, 3),
        "pixel_self": (n, h, w),
        "pixel_self_visual": (n, h, w),
        "saliency": (n, h, w),
        "masks": (n, k, h, (w + 7) // 8),
        "table": (n, k, 10),
        "scalars": (n, 4),
    }
    for name, shape in shapes.items():
        if z[name].shape != shape:
            raise ValueError(f"{path}: {name} of shape {z[name].shape}, expected {shape} (the frames' sizes)")
    if int(z["width"]) != w:
        raise ValueError(f"{path}: width {int(z['width'])}, the images are {w} wide")
    if n and (z["step"].min() < 1 or (max_step is not None and z["step"].max() > max_step)):
        raise ValueError(f"{path}: a step outside 1..{max_step if max_step is not None else 'the run'}")
    valid = z["table"][..., 9] == 1.0
    if not np.isfinite(z["table"][valid][:, :9]).all() or not np.isfinite(z["scalars"]).all():
        raise ValueError(f"{path}: non-finite values in its protoobject table or scalars")
    masks = np.unpackbits(z["masks"], axis=-1, count=w).astype(bool)
    frames = []
    for i, step in enumerate(z["step"]):
        pos = []
        for j in range(k):
            row = z["table"][i, j]
            if not valid[i, j]:
                continue
            pos.append(
                {
                    "slot": int(row[0]),
                    "id": int(row[1]),
                    "p_self": float(row[2]),
                    "p_usable": float(row[3]),
                    "p_moving": float(row[4]),
                    "bbox": tuple(float(v) for v in row[5:9]),
                    "mask": masks[i, j],
                }
            )
        pb, pt, moving, event = z["scalars"][i]
        frames.append(
            {
                "step": int(step),
                "image": z["image"][i],
                "pixel_self": z["pixel_self"][i].astype(np.float32),
                "pixel_self_visual": z["pixel_self_visual"][i].astype(np.float32),
                "saliency": z["saliency"][i].astype(np.float32),
                "protoobjects": pos,
                "p_body_moving": float(pb),
                "p_touch": float(pt),
                "arm_moving": bool(moving),
                "event": bool(event),
            }
        )
    return frames


def run_episode(
    env: Any,
    policy: Callable[[Any], np.ndarray],
    scene: Any,
    seed: int,
    steps: int,
    config: MetricsConfig = DEFAULT,
    on_step: Callable[[int, Any, Mapping[str, Any], list], None] | None = None,
    snapshots: Snapshots | None = None,
) -> dict[str, Any]:
    """Reset ``env`` (the wrapped env) on ``scene`` with ``seed``, act ``steps`` times, score each step.

    Stops early if the env terminates or truncates (the registered limit is 900 steps). A policy that
    declares `policies.oracle.ReadsGroundTruth` is handed the env's ``info`` after the reset and after every
    step, before it acts (the one channel of ground truth to a policy; the perception never sees it).
    """
    if steps < 1:
        raise ValueError(f"steps: expected a positive number of steps, got {steps}")
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed, options={"scene": scene})
    if hasattr(policy, "reset"):
        policy.reset(seed=seed)
    truth = policy.observe_ground_truth if reads_ground_truth(policy) else None  # type: ignore[attr-defined]
    if truth is not None:
        truth(info)
    scorer = EpisodeScorer(info["objects"], config, sample_every=steps_per_second(env))
    t_reset = time.perf_counter() - t0
    t_policy = 0.0
    t_env = 0.0
    t_score = 0.0
    for step in range(1, steps + 1):
        a0 = time.perf_counter()
        action = policy(obs)
        a1 = time.perf_counter()
        obs, _reward, terminated, truncated, info = env.step(action)
        a2 = time.perf_counter()
        if truth is not None:
            truth(info)
        events = scorer.update(step, info)
        if snapshots is not None:
            snapshots.maybe_add(step, obs, info, bool(events))
        if on_step is not None:
            on_step(step, obs, info, events)
        a3 = time.perf_counter()
        t_policy += a1 - a0
        t_env += a2 - a1
        t_score += a3 - a2
        if terminated or truncated:
            break
    record = scorer.result()
    wall = time.perf_counter() - t0
    record["timing"] = {
        "wall_s": round(wall, 3),
        "reset_s": round(t_reset, 3),
        "policy_s": round(t_policy, 3),
        "env_and_perception_s": round(t_env, 3),
        "scoring_s": round(t_score, 3),
        "steps_per_s": round(record["n_steps"] / max(wall - t_reset, 1e-9), 2),
    }
    return record
