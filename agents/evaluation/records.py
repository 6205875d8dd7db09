"""Run records of `selfdisc eval`: ``OUT/runs/<key>.json`` and its ``.frames.npz``, saved atomically,
read back for ``--resume`` only when whole and valid.

`save_record` writes the frames first and the JSON last, each atomically (``agents/storage.py``), so a
record on disk means its frames are complete too. `load_record` returns a saved record only if it was
made by the same run (key, scene, seed, policy spec, model digest, steps) and is whole: a JSON object
with every field the report reads, of the right type and consistent lengths, and, when the run keeps
frames, a ``.frames.npz`` that reads back completely. A record that exists but fails any check is
reported with a `RecordWarning` naming the file and the reason, and the run is made again (its files
are replaced when the new run is saved).
"""

from __future__ import annotations

import json
import os
import warnings
import zipfile
import zlib
from collections.abc import Mapping
from typing import Any

from selfdisc_gym.agents.evaluation.episode import Snapshots, load_snapshots
from selfdisc_gym.agents.storage import write_json

#: What a saved run must match to be resumed: field -> meaning (set by ``evaluate.py``).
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
    "events": (list,),
    "traces": (dict,),
    "timing": (dict,),
}
_LEVELS = ("visual_field", "top_down", "protoobject")
_OBJECT_FIELDS = ("label", "name", "kind", "usable", "discovered_step", "falsely_usable")
_TRACES = ("step", "p_body_moving", "p_touch", "touching", "objects")
#: Largest run record read (a 900-step record is well under 2 MB).
MAX_RECORD_BYTES = 64 << 20


class RecordWarning(UserWarning):
    """A saved run record or its frames could not be used; the run is made again."""


def frames_path(path: str) -> str:
    """The ``.frames.npz`` beside the run record ``path`` (``<key>.json``)."""
    return path[: -len(".json")] + ".frames.npz" if path.endswith(".json") else path + ".frames.npz"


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
    n = rec["n_steps"]
    if not 1 <= n <= int(expect.get("steps_requested", n)) or rec["sample_every"] < 1:
        return f"n_steps {n} / sample_every {rec['sample_every']} out of range"
    for level in _LEVELS:
        counts = rec["levels"].get(level)
        if not isinstance(counts, dict) or not isinstance(counts.get("counts"), list):
            return f"levels[{level!r}] must hold the counts"
    for lvl in ("visual_field", "top_down"):
        if not isinstance(rec["E"].get(lvl), list):
            return f"E[{lvl!r}] must be a list"
    if not all(isinstance(o, dict) and all(k in o for k in _OBJECT_FIELDS) for o in rec["objects"]):
        return f"every object must hold {list(_OBJECT_FIELDS)}"
    traces = rec["traces"]
    if not all(isinstance(traces.get(k), (list, dict)) for k in _TRACES):
        return f"traces must hold {list(_TRACES)}"
    lengths = {k: len(traces[k]) for k in ("step", "p_body_moving", "p_touch")} | {"arm_moving": len(rec["arm_moving"])}
    if set(lengths.values()) != {n}:
        return f"traces of {lengths} steps, expected n_steps = {n}"
    if not isinstance(rec["true_pixels"].get("self"), int) or not isinstance(rec["true_pixels"].get("out"), int):
        return "true_pixels must hold the integer counts 'self' and 'out'"
    return None


def _read(path: str) -> Any:
    size = os.path.getsize(path)
    if size > MAX_RECORD_BYTES:
        raise ValueError(f"{size} bytes, over {MAX_RECORD_BYTES}")
    with open(path, "rb") as f:
        return json.loads(f.read().decode("utf-8"))


def frames_problem(path: str) -> str | None:
    """Why the ``.frames.npz`` at ``path`` cannot be read back whole (None: it can)."""
    try:
        frames = load_snapshots(path)
    except (OSError, EOFError, ValueError, KeyError, IndexError, zipfile.BadZipFile, zlib.error) as error:
        return f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else 'unreadable'}"
    return None if frames else "no frames"


def load_record(path: str, expect: Mapping[str, Any], need_frames: bool) -> dict[str, Any] | None:
    """The saved run at ``path`` if it is a whole record of the run ``expect`` (its `RESUME_KEYS`).

    Returns None, without a warning, when there is no record or it belongs to another run (another
    policy, model file or number of steps); with a `RecordWarning` naming the file when it is broken.
    """
    if not os.path.exists(path):
        return None
    try:
        rec = _read(path)
    except (OSError, UnicodeDecodeError, ValueError) as error:  # JSONDecodeError is a ValueError
        return _broken(path, f"not a readable JSON record ({type(error).__name__}: {error})")
    if _other_run(rec, expect):
        return None  # a record of another run: made again, as it should be
    why = problem(rec, expect)
    if why is not None:
        return _broken(path, why)
    if need_frames and int(rec.get("frames_saved", 1)) > 0:
        npz = frames_path(path)
        if not os.path.exists(npz):
            return _broken(npz, "missing")
        why = frames_problem(npz)
        if why is not None:
            return _broken(npz, why)
    return rec


def _other_run(rec: Any, expect: Mapping[str, Any]) -> bool:
    """Whether ``rec`` says it was made by another run than ``expect`` (a file scene: also other specs)."""
    if not isinstance(rec, dict):
        return False
    if any(k in rec and rec[k] != v for k, v in expect.items()):
        return True
    return "scene_specs" in expect and rec.get("scene_specs") != expect["scene_specs"]


def _broken(path: str, why: str) -> dict[str, Any] | None:
    """Warn that the record or frames at ``path`` are broken; None (the run is made again)."""
    warnings.warn(f"--resume: {path}: {why}; running it again", RecordWarning, stacklevel=3)
    return None


def save_record(path: str, rec: dict[str, Any], snapshots: Snapshots | None = None) -> None:
    """Write the frames (if any) and then the record, each atomically; ``rec["frames_saved"]`` counts the frames."""
    if snapshots is not None:
        rec["frames_saved"] = len(snapshots.frames)
        if snapshots.frames:
            snapshots.save(frames_path(path))
    write_json(path, rec, indent=None)
