"""Run records of `selfdisc eval`: ``OUT/runs/<key>.json`` and its ``.frames.npz``, saved atomically,
read back for ``--resume`` only when whole, valid and made by the same run.

This module owns the record's schema (`problem`). `save_record` writes the frames first and the JSON
last, each atomically (``agents/storage.py``), so a record on disk means its frames are complete too.
`load_record` reads a record through ``selfdisc_gym.files`` (a regular file of at most
`MAX_RECORD_BYTES`, JSON nested at most 64 deep) and returns it only if

- it was made by the same run: key, scene, seed, policy spec, model digest, steps, a file scene's specs
  (`RESUME_KEYS`);
- it is whole: a JSON object with every field the report reads, each of the right type;
- its numbers hold together within the run's own bounds: counts are non-negative integers; 1 to 20
  objects with unique integer labels; ``usable_total`` is the number of usable objects and
  ``discovered`` (so at most ``usable_total``) of those discovered; ``false_protoobjects`` at least the
  false discoveries' protoobjects and at most `MAX_PROTOOBJECTS` a step; every step lies in
  ``1..n_steps`` and ``n_steps`` is at most the steps asked for; every per-step list is ``n_steps``
  long; probabilities and E lie in [0, 1]; the confusion counts' rows sum to ``true_pixels``;
  ``frames_saved`` lies in ``0..n_steps``; ``persistence`` counts at most ``n_steps`` frames per
  object and reads at most the frames it counts;
- when the run keeps frames, its ``.frames.npz`` reads back whole within its declared sizes
  (``episode.load_snapshots``) and holds ``frames_saved`` frames of steps within the run.

Anything else is reported with a `RecordWarning` naming the file and the reason, every time it is
met, and the run is made again (its files are replaced when the new run is saved); a record made with
other settings names the first differing one ("made with steps_requested = 60, this evaluation has 30").
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping
from typing import Any

from selfdisc_gym.agents.evaluation.episode import SCORED, Snapshots, load_snapshots
from selfdisc_gym.agents.storage import write_json

from selfdisc_gym.files import read_json

#: What a saved run must match to be resumed (set by ``evaluate.py``; a file scene's also ``scene_specs``).
RESUME_KEYS = ("key", "scene", "seed", "policy", "policy_spec", "policy_digest", "steps_requested")
#: Top-level fields the report and the pictures read, with their JSON types.
FIELDS: dict[str, tuple[type, ...]] = {
    "n_steps": (int,),
    "sample_every": (int,),
    "levels": (dict,),
    "true_pixels": (dict,),
    "E": (dict,),
    "sampled_index": (list,),
    "arm_moving": (list,),
    "objects": (list,),
    "usable_total": (int,),
    "discovered": (int,),
    "false": (list,),
    "false_protoobjects": (int,),
    "steps_to_all": (int, type(None)),
    "persistence": (dict,),
    "events": (list,),
    "traces": (dict,),
    "timing": (dict,),
}
#: Largest run record read (a 900-step record is about 100 kB).
MAX_RECORD_BYTES = 16 << 20
#: Most objects in one scene (``scenes.validate_scene``).
MAX_OBJECTS = 20
#: Most protoobjects a frame holds, for the bound on ``false_protoobjects`` (one per working-memory
#: slot: 6 by default).
MAX_PROTOOBJECTS = 64


class RecordWarning(UserWarning):
    """A saved run record or its frames could not be used; the run is made again."""


class _Bad(Exception):
    """One reason a record is not whole (the message); raised by the checks below, caught by `problem`."""


def run_key(scene: str, seed: int, policy: str) -> str:
    """The key of a run, also its record's file name without ``.json``: ``paper-8__s0__naive``."""
    return f"{scene}__s{seed}__{policy}"


def _int(value: Any, where: str, low: int = 0, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _Bad(f"{where} must be an integer, got {_show(value)}")
    if value < low or (high is not None and value > high):
        span = f"in {low}..{high}" if high is not None else f">= {low}"
        raise _Bad(f"{where} must be {span}, got {value if abs(value) < 10**20 else _show(value)}")
    return value


def _prob(value: Any, where: str, none: bool = True) -> None:
    if value is None and none:
        return
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 <= value <= 1.0:
        raise _Bad(f"{where} must be a number in [0, 1]{' or null' if none else ''}, got {_show(value)}")


def _list(value: Any, where: str, length: int | None = None) -> list[Any]:
    if not isinstance(value, list):
        raise _Bad(f"{where} must be a list, got {_show(value)}")
    if length is not None and len(value) != length:
        raise _Bad(f"{where} holds {len(value)} values, expected n_steps = {length}")
    return value


def _dict(value: Any, where: str, keys: tuple[str, ...] = ()) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise _Bad(f"{where} must be an object, got {_show(value)}")
    missing = [k for k in keys if k not in value]
    if missing:
        raise _Bad(f"{where} lacks {missing}")
    return value


def _show(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _counts(value: Any, where: str) -> list[list[int]]:
    rows = _list(value, where)
    if len(rows) != 2 or not all(isinstance(r, list) and len(r) == 3 for r in rows):
        raise _Bad(f"{where} must be 2 rows (true self, out) of 3 counts (predicted self, out, unknown)")
    for i, row in enumerate(rows):
        for j, c in enumerate(row):
            _int(c, f"{where}[{i}][{j}]")
    return rows


def _check(rec: dict[str, Any], steps: int) -> None:
    """Raise `_Bad` with the first reason the fields of ``rec`` do not hold together (types checked)."""
    n = _int(rec["n_steps"], "n_steps", 1, steps)
    _int(rec["sample_every"], "sample_every", 1)
    pixels = _dict(rec["true_pixels"], "true_pixels", ("self", "out"))
    totals = (_int(pixels["self"], "true_pixels.self"), _int(pixels["out"], "true_pixels.out"))
    levels = _dict(rec["levels"], "levels", SCORED)
    for lvl in SCORED:
        level = _dict(levels[lvl], f"levels.{lvl}", ("counts", "counts_1hz"))
        counts = _counts(level["counts"], f"levels.{lvl}.counts")
        sampled = _counts(level["counts_1hz"], f"levels.{lvl}.counts_1hz")
        for i in range(2):
            if sum(counts[i]) > totals[i] or any(s > c for s, c in zip(sampled[i], counts[i], strict=True)):
                raise _Bad(f"levels.{lvl}: counts beyond the true pixels {list(totals)} or counts_1hz beyond counts")
    e = _dict(rec["E"], "E", ("visual_field", "top_down"))
    for lvl in ("visual_field", "top_down"):
        for i, x in enumerate(_list(e[lvl], f"E.{lvl}", n)):
            _prob(x, f"E.{lvl}[{i}]")
    every = rec["sample_every"]
    if rec["sampled_index"] != [i for i in range(n) if (i + 1) % every == 0]:
        raise _Bad(f"sampled_index must be every {every}-th step of {n}")
    if not all(isinstance(m, bool) for m in _list(rec["arm_moving"], "arm_moving", n)):
        raise _Bad("arm_moving must be true or false at every step")
    objects = rec["objects"]
    if not 1 <= len(objects) <= MAX_OBJECTS:
        raise _Bad(f"objects must hold 1 to {MAX_OBJECTS} objects, got {len(objects)}")
    labels = []
    for i, o in enumerate(objects):
        where = f"objects[{i}]"
        _dict(o, where, ("label", "name", "kind", "usable", "discovered_step", "falsely_usable"))
        labels.append(_int(o["label"], f"{where}.label"))
        if not isinstance(o["name"], str) or not isinstance(o["kind"], str):
            raise _Bad(f"{where}: name and kind must be text")
        if not isinstance(o["usable"], bool) or not isinstance(o["falsely_usable"], bool):
            raise _Bad(f"{where}: usable and falsely_usable must be true or false")
        if o["discovered_step"] is not None:
            _int(o["discovered_step"], f"{where}.discovered_step", 1, n)
            if not o["usable"]:
                raise _Bad(f"{where}: discovered_step given for an object that is not usable")
    if len(set(labels)) != len(labels):
        raise _Bad(f"objects' labels must be unique, got {labels}")
    usable = sum(o["usable"] for o in objects)
    found = sum(o["discovered_step"] is not None for o in objects)
    if _int(rec["usable_total"], "usable_total", 0, MAX_OBJECTS) != usable:
        raise _Bad(f"usable_total {rec['usable_total']} but {usable} of the objects are usable")
    if _int(rec["discovered"], "discovered", 0, usable) != found:
        raise _Bad(f"discovered {rec['discovered']} but {found} of the objects have a discovered_step")
    false_ids = set()
    for i, f in enumerate(rec["false"]):
        _dict(f, f"false[{i}]", ("label", "what", "step", "protoobject_id"))
        _int(f["label"], f"false[{i}].label")
        _int(f["step"], f"false[{i}].step", 1, n)
        false_ids.add(_int(f["protoobject_id"], f"false[{i}].protoobject_id"))
        if not isinstance(f["what"], str):
            raise _Bad(f"false[{i}].what must be text")
    _int(rec["false_protoobjects"], "false_protoobjects", len(false_ids), n * MAX_PROTOOBJECTS)
    if rec["steps_to_all"] is not None:
        _int(rec["steps_to_all"], "steps_to_all", 0, n)
    kept = _dict(rec["persistence"], "persistence", ("frames", "read"))
    frames = _int(kept["frames"], "persistence.frames", 0, n * MAX_OBJECTS)
    _int(kept["read"], "persistence.read", 0, frames)
    for i, ev in enumerate(rec["events"]):
        _dict(ev, f"events[{i}]", ("step", "event", "label"))
        _int(ev["step"], f"events[{i}].step", 1, n)
    traces = _dict(rec["traces"], "traces", ("step", "p_body_moving", "p_touch", "touching", "objects"))
    if traces["step"] != list(range(1, n + 1)):
        raise _Bad(f"traces.step must be the steps 1..{n}")
    for key in ("p_body_moving", "p_touch"):
        for i, x in enumerate(_list(traces[key], f"traces.{key}", n)):
            _prob(x, f"traces.{key}[{i}]")
    for i, t in enumerate(_list(traces["touching"], "traces.touching", n)):
        if not isinstance(t, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in t):
            raise _Bad(f"traces.touching[{i}] must be a list of labels")
    per_object = _dict(traces["objects"], "traces.objects")
    if set(per_object) != {str(lbl) for lbl in labels}:
        raise _Bad(f"traces.objects must hold the objects' labels {labels}, got {sorted(per_object)}")
    for lbl, row in per_object.items():
        for key in ("p_self", "p_usable", "p_moving"):
            for i, x in enumerate(
                _list(_dict(row, f"traces.objects.{lbl}", (key,))[key], f"traces.objects.{lbl}.{key}", n)
            ):
                _prob(x, f"traces.objects.{lbl}.{key}[{i}]")
    for key, value in rec["timing"].items():
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
            raise _Bad(f"timing.{key} must be a finite number >= 0, got {_show(value)}")
    if "frames_saved" in rec:
        _int(rec["frames_saved"], "frames_saved", 0, n)


def problem(rec: Any, expect: Mapping[str, Any]) -> str | None:
    """Why ``rec`` is not a whole record of the run ``expect`` describes (None: it is)."""
    if not isinstance(rec, dict):
        return f"expected a JSON object, got {type(rec).__name__}"
    missing = [k for k in (*RESUME_KEYS, *FIELDS) if k not in rec]
    if missing:
        return f"fields {missing} missing"
    for key, kinds in FIELDS.items():
        value = rec[key]
        if isinstance(value, bool) or not isinstance(value, kinds):
            return f"field {key!r} must be {' or '.join(k.__name__ for k in kinds)}, got {type(value).__name__}"
    steps = expect.get("steps_requested")
    try:
        _check(rec, steps if isinstance(steps, int) and not isinstance(steps, bool) else rec["n_steps"])
    except _Bad as why:
        return str(why)
    return None


def frames_path(path: str) -> str:
    """The ``.frames.npz`` beside the run record ``path`` (``<key>.json``)."""
    return path[: -len(".json")] + ".frames.npz" if path.endswith(".json") else path + ".frames.npz"


def frames_problem(path: str, frames: int | None = None, steps: int | None = None) -> str | None:
    """Why the ``.frames.npz`` at ``path`` cannot be read back whole (None: it can); ``frames``: how many
    it must hold, ``steps``: the last step they may show."""
    try:
        loaded = load_snapshots(path, max_step=steps)
    except ValueError as error:
        text = str(error)
        return text[len(path) + 2 :] if text.startswith(f"{path}: ") else text
    if not loaded:
        return "no frames"
    if frames is not None and len(loaded) != frames:
        return f"{len(loaded)} frames, the record says frames_saved = {frames}"
    return None


def load_record(path: str, expect: Mapping[str, Any], need_frames: bool) -> dict[str, Any] | None:
    """The saved run at ``path`` if it is a whole record of the run ``expect`` (its `RESUME_KEYS`).

    Returns None, without a warning, when there is no record; with a `RecordWarning` naming the file
    when it is broken or was made by another run (another policy, model file, steps or scene specs).
    """
    if not os.path.lexists(path):
        return None
    try:
        rec = read_json(path, MAX_RECORD_BYTES, path)
    except ValueError as error:
        text = str(error)
        return _broken(path, f"not a readable JSON record ({text[len(path) + 2 :] if text.startswith(path) else text})")
    other = _other_run(rec, expect)
    if other is not None:
        return _broken(path, other)
    why = problem(rec, expect)
    if why is not None:
        return _broken(path, why)
    saved = rec.get("frames_saved", 1)
    if need_frames and saved > 0:
        npz = frames_path(path)
        if not os.path.lexists(npz):
            return _broken(npz, "missing")
        why = frames_problem(npz, rec.get("frames_saved"), rec["n_steps"])
        if why is not None:
            return _broken(npz, why)
    return rec


def _other_run(rec: Any, expect: Mapping[str, Any]) -> str | None:
    """How ``rec`` says it was made by another run than ``expect`` (None: the same, or no saying)."""
    if not isinstance(rec, dict):
        return None
    for key, value in expect.items():
        if key in rec and rec[key] != value or (key == "scene_specs" and rec.get(key) != value):
            return f"made with {key} = {_show(rec.get(key))}, this evaluation has {_show(value)}"
    return None


def _broken(path: str, why: str) -> dict[str, Any] | None:
    """Warn that the record or frames at ``path`` cannot be used; None (the run is made again)."""
    warnings.warn(f"--resume: {path}: {why}; running it again", RecordWarning, stacklevel=3)
    return None


def save_record(path: str, rec: dict[str, Any], snapshots: Snapshots | None = None) -> None:
    """Write the frames (if any) and then the record, each atomically; ``rec["frames_saved"]`` counts the frames."""
    if snapshots is not None:
        rec["frames_saved"] = len(snapshots.frames)
        if snapshots.frames:
            snapshots.save(frames_path(path))
    write_json(path, rec, indent=None)
