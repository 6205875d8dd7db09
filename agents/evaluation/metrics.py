"""Scoring perception against the simulator's ground truth (the paper's section V-D, Fig. 7).

These functions read ``info["seg"]`` and the other ground-truth keys, so they live in ``agents/`` and
never in the perception path. Declared choices (summarised in ``docs/ARCHITECTURE.md``, "Evaluation"):

- A pixel is *self* where P(S) > 0.6, *out* where P(S) < 0.4, *unknown* otherwise.
- Ground truth: seg label 1 (the robot) is self, every other pixel (background, objects) is out.
- Confusion rows are percentages of each true class: self row (self, out, unknown), out row
  (out, self, unknown). Three levels: the visual field without top-down
  (``pixel_self_visual``), with top-down (``pixel_self``), and the protoobject level.
- Protoobject level: each working-memory protoobject labels the pixels of its mask by its own P(self)
  with the same thresholds; only *attended* pixels (under at least one mask) are scored, pixels under
  no protoobject are left out (the level's coverage is reported beside it). Where masks overlap, the
  protoobject in the lowest slot labels the pixel.
- E = tp / (tp + fp + fn) on the self class with unknown counted as not self (the self mask's IoU);
  a frame with no true and no detected self pixel has no E and is skipped.
- Matching: a protoobject is matched to the seg label holding the plurality of its mask pixels (ties
  go to the lower label, so background wins a tie). A usable object is *discovered* at the first step
  a protoobject matched to it has P(usable) > 0.5; a protoobject matched to anything else (a fixed
  object, a sticker, the background or the robot) passing 0.5 is a *false discovery*, counted once per
  (episode, label).
- Persistence: after an object's discovery step, every later frame in which it is mostly in view is
  counted (at least ``persistence_min_pixels`` of its pixels, and at least ``persistence_min_share`` of
  the most it has shown in the episode so far: an object the arm covers but for a sliver, or pushed
  mostly out of the image, is not in view for a user either), and it is *read* in that frame when
  some of its pixels are attended (covered by a visible protoobject's mask) and at least half of its
  attended pixels read P(usable) > 0.5 in the usable map (``info["perception"]["usable_map"]``: each
  pixel the highest learned P(usable) of the protoobjects covering it, none on pixels the top-down level
  reads self). An object in view but unattended, attended under a protoobject that starts again from the
  prior, or read as self, is not read. Attended pixels, not all
  pixels, are the base because a mask may hold one face of an object (the segmentation's share is scored
  by the layers' confusion counts, not here). The share read over all counted frames says how much of
  what was learned stays learned.
- AUDC, the area under the discovery curve: the mean over the episode's steps 1..n of the share of
  the scene's usable objects discovered by that step (an object discovered at step d counts from step d
  on), ``sum over discovered objects of (n - d + 1) / (n * usable)`` (`audc`). 1 would be every object
  discovered at the first step, 0 none ever; it rewards finding objects early and finding more of them,
  and is defined when not everything is found (where the steps to all are not). None for a scene
  without usable objects. A policy's AUDC is the mean of its runs' (`audc_of_runs`).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from selfdisc_gym.wrappers.wrapper import SELF_READ

#: predicted-class codes; also the column order of the self row
SELF, OUT, UNKNOWN = 0, 1, 2
#: code for pixels no protoobject covers (protoobject level only)
UNATTENDED = -1
#: the three scored levels, as named in results.json
LEVELS = ("visual_field", "top_down", "protoobject")


@dataclass(frozen=True)
class MetricsConfig:
    """Thresholds and labels of the scoring protocol."""

    self_threshold: float = 0.6  # P(S) above -> self; declared choice (module docstring)
    out_threshold: float = 0.4  # P(S) below -> out; declared choice (module docstring)
    usable_threshold: float = 0.5  # P(usable) above -> discovered (module docstring)
    background_label: int = 0  # seg label of the background; docs/ARCHITECTURE.md info["seg"]
    robot_label: int = 1  # seg label of the robot (the true self); docs/ARCHITECTURE.md info["seg"]
    persistence_min_pixels: int = 20  # visible pixels for a frame to count in persistence (module docstring)
    persistence_min_share: float = 0.5  # share of its most pixels shown so far, idem

    def __post_init__(self) -> None:
        if not 0.0 <= self.out_threshold <= self.self_threshold <= 1.0:
            raise ValueError(
                f"thresholds: expected 0 <= out_threshold <= self_threshold <= 1, got "
                f"out_threshold={self.out_threshold}, self_threshold={self.self_threshold}"
            )
        if not 0.0 <= self.persistence_min_share <= 1.0:
            raise ValueError(f"persistence_min_share: expected a share in [0, 1], got {self.persistence_min_share}")
        if self.persistence_min_pixels < 1:
            raise ValueError(f"persistence_min_pixels: expected at least 1, got {self.persistence_min_pixels}")


DEFAULT = MetricsConfig()


def _check_map(name: str, arr: Any, shape: tuple[int, ...] | None = None) -> np.ndarray:
    a = np.asarray(arr)
    if a.ndim != 2:
        raise ValueError(f"{name}: expected a 2-D (H, W) array, got shape {a.shape}")
    if shape is not None and a.shape != shape:
        raise ValueError(f"{name}: expected shape {shape} (the shape of info['seg']), got {a.shape}")
    return a


def classify(p_self: np.ndarray, config: MetricsConfig = DEFAULT) -> np.ndarray:
    """Per-pixel class codes (SELF, OUT, UNKNOWN) of a P(self) map by the 0.6 / 0.4 thresholds."""
    p = np.asarray(p_self, dtype=np.float32)
    if not np.isfinite(p).all():
        raise ValueError("p_self: expected finite probabilities, got NaN or inf")
    codes = np.full(p.shape, UNKNOWN, dtype=np.int8)
    codes[p > config.self_threshold] = SELF
    codes[p < config.out_threshold] = OUT
    return codes


def confusion_counts(pred: np.ndarray, true_self: np.ndarray) -> np.ndarray:
    """Pixel counts (2, 3): rows true (self, out), columns predicted (self, out, unknown).

    Pixels whose code is UNATTENDED (negative) are not counted.
    """
    pred = np.asarray(pred)
    true_self = np.asarray(true_self, dtype=bool)
    if pred.shape != true_self.shape:
        raise ValueError(f"pred: expected the shape of true_self {true_self.shape}, got {pred.shape}")
    # one pass, no boolean indexing: bin = 4 * is_self + (code + 1), code + 1 = 0 for UNATTENDED
    idx = (true_self.astype(np.uint8) << 2) + (pred.astype(np.int8) + 1).astype(np.uint8)
    c = np.bincount(idx.ravel(), minlength=8).reshape(2, 4)
    return np.stack([c[1, 1:], c[0, 1:]]).astype(np.int64)


def matching_e(counts: np.ndarray) -> float | None:
    """E = tp / (tp + fp + fn) on self (section V-D), unknown counted as not self; None if 0 / 0."""
    c = np.asarray(counts)
    tp = int(c[0, SELF])
    fn = int(c[0, OUT] + c[0, UNKNOWN])
    fp = int(c[1, SELF])
    den = tp + fp + fn
    return None if den == 0 else tp / den


def confusion_rows(counts: np.ndarray) -> dict[str, dict[str, float | None]]:
    """Percentages of each true class, in the results.json layout (None for an empty class)."""
    c = np.asarray(counts, dtype=np.float64)

    def pct(row: int, col: int) -> float | None:
        n = c[row].sum()
        return None if n == 0 else float(100.0 * c[row, col] / n)

    return {
        "self": {"self": pct(0, SELF), "out": pct(0, OUT), "unknown": pct(0, UNKNOWN)},
        "out": {"out": pct(1, OUT), "self": pct(1, SELF), "unknown": pct(1, UNKNOWN)},
    }


def protoobject_prediction(
    protoobjects: Sequence[Mapping[str, Any]], shape: tuple[int, int], config: MetricsConfig = DEFAULT
) -> np.ndarray:
    """Pixel codes at the protoobject level: each mask's pixels take the class of its P(self).

    Pixels under no mask are UNATTENDED; where masks overlap the lowest slot wins.
    """
    pred = np.full(shape, UNATTENDED, dtype=np.int8)
    order = sorted(protoobjects, key=lambda po: int(po["slot"]), reverse=True)  # lowest slot written last
    for po in order:
        if np.size(po["mask"]) == 0:
            continue
        mask = _check_map("protoobject mask", po["mask"], shape).astype(bool, copy=False)
        p = float(po["p_self"])
        code = SELF if p > config.self_threshold else OUT if p < config.out_threshold else UNKNOWN
        pred[mask] = code
    return pred


def match_label(mask: np.ndarray, seg: np.ndarray) -> int | None:
    """The seg label holding the plurality of the mask's pixels (ties -> lower label); None if empty."""
    mask = np.asarray(mask, dtype=bool)
    if mask.size == 0:
        return None
    labels = seg[_check_map("protoobject mask", mask, seg.shape)]
    if labels.size == 0:
        return None
    if labels.min() < 0:
        raise ValueError(f"seg: expected labels >= 0, got {int(labels.min())}")
    return int(np.argmax(np.bincount(labels)))


class DiscoveryTracker:
    """Discovery and false discovery over one episode (section V-B, Fig. 7 last column).

    ``objects`` is ``info["objects"]`` (dicts with ``label``, ``name``, ``kind``, ``usable``).
    """

    def __init__(self, objects: Iterable[Mapping[str, Any]], config: MetricsConfig = DEFAULT) -> None:
        self.config = config
        self.objects = {int(o["label"]): dict(o) for o in objects}
        self.usable = sorted(lbl for lbl, o in self.objects.items() if bool(o["usable"]))
        #: label -> (first step, protoobject id) of discovery
        self.discovered: dict[int, tuple[int, int]] = {}
        #: label -> (first step, protoobject id) of a false discovery
        self.false: dict[int, tuple[int, int]] = {}
        self.false_ids: set[int] = set()
        self.steps_to_all: int | None = None if self.usable else 0

    def describe(self, label: int) -> str:
        if label in self.objects:
            o = self.objects[label]
            return f"{o['name']} ({o['kind']})"
        return "the robot" if label == self.config.robot_label else "the background"

    def update(
        self, step: int, protoobjects: Sequence[Mapping[str, Any]], seg: np.ndarray
    ) -> list[tuple[str, int, int]]:
        """Match every protoobject; return new events ("discovered" | "false", label, protoobject id)."""
        events: list[tuple[str, int, int]] = []
        for po in protoobjects:
            if float(po["p_usable"]) <= self.config.usable_threshold:
                continue
            label = match_label(po["mask"], seg)
            if label is None:
                continue
            pid = int(po["id"])
            if label in self.usable:
                if label not in self.discovered:
                    self.discovered[label] = (step, pid)
                    events.append(("discovered", label, pid))
            else:
                self.false_ids.add(pid)
                if label not in self.false:
                    self.false[label] = (step, pid)
                    events.append(("false", label, pid))
        if self.steps_to_all is None and len(self.discovered) == len(self.usable):
            self.steps_to_all = step
        return events


def usable_map(
    protoobjects: Sequence[Mapping[str, Any]], shape: tuple[int, int], pixel_self: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """((H, W) float32, (H, W) bool): what ``info["perception"]["usable_map"]`` holds, each pixel the
    highest learned P(usable) (``learned_usable``, else ``p_usable``) of the protoobjects whose mask covers
    it, 0 where none does and where ``pixel_self`` > ``SELF_READ``; and whether any mask covers it."""
    out = np.zeros(shape, dtype=np.float32)
    attended = np.zeros(shape, dtype=bool)
    for po in protoobjects:
        if np.size(po["mask"]) == 0:
            continue
        mask = _check_map("protoobject mask", po["mask"], shape).astype(bool, copy=False)
        out[mask] = np.maximum(out[mask], np.float32(po.get("learned_usable", po["p_usable"])))
        attended |= mask
    if pixel_self is not None:
        out[_check_map("pixel_self", pixel_self, shape) > SELF_READ] = 0.0
    return out, attended


class PersistenceTracker:
    """How often a discovered object reads usable afterwards (module docstring, "Persistence")."""

    def __init__(self, config: MetricsConfig = DEFAULT) -> None:
        self.config = config
        self.frames = 0  # frames counted: a discovered object in view after its discovery step
        self.read = 0  # of those, the frames in which it read usable
        self.per_label: dict[int, list[int]] = {}  # label -> [frames, read]
        self.most: dict[int, int] = {}  # label -> the most pixels it has shown so far

    def update(
        self,
        seg: np.ndarray,
        usable: np.ndarray,
        attended: np.ndarray,
        discovered: Mapping[int, tuple[int, int]],
        step: int,
    ) -> None:
        """Count this frame for every object discovered before ``step`` (``usable``, ``attended``: the
        pair `usable_map` returns)."""
        n_lab = int(seg.max()) + 1
        in_view = np.bincount(seg.ravel(), minlength=n_lab)
        for lbl in np.flatnonzero(in_view).tolist():
            self.most[lbl] = max(self.most.get(lbl, 0), int(in_view[lbl]))
        labels = [lbl for lbl, (first, _) in discovered.items() if first < step and lbl < n_lab]
        if not labels:
            return
        seen = np.bincount(seg[attended], minlength=n_lab)
        on = np.bincount(seg[attended & (usable > self.config.usable_threshold)], minlength=n_lab)
        c = self.config
        for lbl in labels:
            n = int(in_view[lbl])
            if n < c.persistence_min_pixels or n < c.persistence_min_share * self.most[lbl]:
                continue
            ok = int(seen[lbl]) > 0 and 2 * int(on[lbl]) >= int(seen[lbl])
            row = self.per_label.setdefault(lbl, [0, 0])
            row[0] += 1
            row[1] += int(ok)
            self.frames += 1
            self.read += int(ok)


def object_traces_step(
    protoobjects: Sequence[Mapping[str, Any]], seg: np.ndarray, labels: Iterable[int]
) -> dict[int, tuple[float, float, float]]:
    """For each label, (p_self, p_usable, p_moving) of its matched protoobject with the highest
    P(usable) this step; NaNs where no protoobject is matched to it."""
    best: dict[int, tuple[float, float, float]] = {int(lbl): (np.nan, np.nan, np.nan) for lbl in labels}
    for po in protoobjects:
        label = match_label(po["mask"], seg)
        if label is None or label not in best:
            continue
        row = (float(po["p_self"]), float(po["p_usable"]), float(po["p_moving"]))
        if np.isnan(best[label][1]) or row[1] > best[label][1]:
            best[label] = row
    return best


def audc(discovered_steps: Iterable[int | None], n_steps: int, usable: int) -> float | None:
    """The area under the discovery curve (module docstring, "AUDC") of one run: ``discovered_steps`` the
    discovery step (1..``n_steps``) of each usable object discovered (None entries, the undiscovered, are
    skipped), ``n_steps`` the episode's length, ``usable`` the number of usable objects; None if 0."""
    if isinstance(n_steps, bool) or not isinstance(n_steps, (int, np.integer)) or n_steps < 1:
        raise ValueError(f"n_steps: expected the episode's length, an integer >= 1, got {n_steps!r}")
    if isinstance(usable, bool) or not isinstance(usable, (int, np.integer)) or usable < 0:
        raise ValueError(f"usable: expected a number of usable objects >= 0, got {usable!r}")
    steps = [d for d in discovered_steps if d is not None]
    if len(steps) > usable:
        raise ValueError(f"discovered_steps: {len(steps)} discoveries, more than the {usable} usable objects")
    for d in steps:
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 1 <= d <= n_steps:
            raise ValueError(f"discovered_steps: expected steps in 1..{n_steps} (n_steps), got {d!r}")
    if usable == 0:
        return None
    return float(sum(n_steps - int(d) + 1 for d in steps) / (n_steps * usable))


def record_audc(record: Mapping[str, Any]) -> float | None:
    """`audc` of a run record (``episode.py``'s): its objects' ``discovered_step``, ``n_steps`` and
    ``usable_total``, which every record holds (``records.py`` checks them), so no run is made again."""
    steps = [o["discovered_step"] for o in record["objects"] if o["usable"]]
    return audc(steps, int(record["n_steps"]), int(record["usable_total"]))


def audc_of_runs(records: Iterable[Mapping[str, Any]]) -> float | None:
    """The mean of the runs' AUDC over the runs with usable objects (None if none has any)."""
    values = [v for v in (record_audc(r) for r in records) if v is not None]
    return float(np.mean(values)) if values else None
