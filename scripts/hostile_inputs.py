"""Hostile and broken inputs, built on purpose, and the harness that tries them all.

    python scripts/hostile_inputs.py [--random 40] [--seed 0] [--out docs/RELIABILITY.md]

The builders (used by ``tests/`` and ``scripts/reliability.py``) take a genuine run record, frames
file, model or checkpoint and return broken copies, ``name -> (content or path, what it stands for)``:
`broken_records`, `made_up_records`, `special_files`, `broken_frames`, `broken_models`,
`broken_checkpoints`, and the two model zips that carry code. Every payload here only creates a marker
file (its path is given), so a test can tell whether anything from a file was executed.

The harness (`main`) builds every input (`build_cases`: run records, frames files, model files,
checkpoints, scene files, notes, env actions and lifetime, wrapper images, CLI options), each built case
and ``--random`` random variations of a genuine file per kind, tries each in a child process forked
for it (`run_case`: at most ``--timeout`` seconds, its peak memory above its start measured), and
writes docs/RELIABILITY.md's table: per kind, how many were tried, tracebacks (any exception but the
promised one-line refusal naming the input, or a warning naming the record), hangs, inputs over the
memory limit, and silent mixes (a broken input taken as good, or a taken one whose report or action
is impossible). Exit code 1 if any cell but "tried" is not 0. ``tests/agents/evaluation/test_records.py``
runs a fast subset in its own process.
"""

from __future__ import annotations

import base64
import copy
import io
import json
import os
import pickle
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


class _Payload:
    """Pickles to a call of ``eval`` on ``source``: unpickling it runs the code."""

    def __init__(self, source: str) -> None:
        self.source = source

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        return (eval, (self.source,))


def _touch(marker: Path) -> str:
    return f"open({str(marker)!r}, 'w').close()"


def _rewrite(source: Path, target: Path, edit: Any) -> Path:
    with zipfile.ZipFile(source) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    data = json.loads(members["data"])
    edit(data)
    members["data"] = json.dumps(data, indent=4).encode()
    with zipfile.ZipFile(target, "w") as archive:
        for name, raw in members.items():
            archive.writestr(name, raw)
    return target


def model_with_extra_entry(source: Path, target: Path, marker: Path) -> Path:
    """``source`` with one more pickled entry in ``data`` that creates ``marker`` when unpickled."""

    def edit(data: dict[str, Any]) -> None:
        payload = base64.b64encode(pickle.dumps(_Payload(_touch(marker)))).decode()
        data["evil"] = {":type:": "<class 'NoneType'>", ":serialized:": payload}

    return _rewrite(source, target, edit)


def model_with_hidden_payload(source: Path, target: Path, marker: Path) -> Path:
    """``source`` whose genuine ``observation_space`` entry, when unpickled, creates ``marker`` and then
    returns the genuine space, so a loader that unpickles it goes on as if nothing happened."""

    def edit(data: dict[str, Any]) -> None:
        genuine = base64.b64decode(data["observation_space"][":serialized:"])
        source_code = f"({_touch(marker)}, __import__('pickle').loads({genuine!r}))[1]"
        data["observation_space"][":serialized:"] = base64.b64encode(pickle.dumps(_Payload(source_code))).decode()

    return _rewrite(source, target, edit)


#: Broken run records: name -> (JSON text or bytes written as the record, what it stands for).
def broken_records(resume_keys: dict[str, Any]) -> dict[str, tuple[bytes, str]]:
    """The contents of a run record that a crash, a stray edit or a full disk can leave."""
    return {
        "keys-only": (json.dumps(resume_keys).encode(), "the resume keys but no content"),
        "list": (b"[]", "JSON []"),
        "null": (b"null", "JSON null"),
        "garbage": (bytes(range(256)) * 4, "binary garbage"),
        "truncated-json": (json.dumps({**resume_keys, "objects": []})[:-7].encode(), "a JSON cut short"),
    }


def truncate(path: Path, fraction: float = 0.5) -> None:
    """Cut ``path`` to ``fraction`` of its size (a write interrupted half way)."""
    raw = path.read_bytes()
    path.write_bytes(raw[: int(len(raw) * fraction)])


def _set(rec: dict[str, Any], dotted: str, value: Any) -> bytes:
    """``rec`` with the field at ``dotted`` (``levels.top_down.counts``, ``objects.0.label``) set to ``value``."""
    out = copy.deepcopy(rec)
    *path, last = dotted.split(".")
    node: Any = out
    for key in path:
        node = node[int(key)] if isinstance(node, list) else node[key]
    node[int(last) if isinstance(node, list) else last] = value
    return json.dumps(out).encode()


def made_up_records(rec: dict[str, Any]) -> dict[str, tuple[bytes, str]]:
    """Records of well-formed JSON whose numbers cannot come from the run (``rec``: a genuine record)."""
    n = rec["n_steps"]
    return {
        "discovered-999": (_set(rec, "discovered", 999), '`"discovered": 999` in a run of few usable objects'),
        "false-negative": (_set(rec, "false_protoobjects", -5), '`"false_protoobjects": -5`'),
        "usable-over": (_set(rec, "usable_total", 999), '`"usable_total": 999`'),
        "counts-text": (_set(rec, "levels.visual_field.counts", ["x"]), '`"counts": ["x"]`'),
        "counts-negative": (_set(rec, "levels.top_down.counts", [[-1, 0, 0], [0, 0, 0]]), "a negative pixel count"),
        "frames-text": (_set(rec, "frames_saved", "many"), '`"frames_saved": "many"`'),
        "frames-list": (_set(rec, "frames_saved", []), '`"frames_saved": []`'),
        "frames-over": (_set(rec, "frames_saved", n + 1), "more frames saved than steps"),
        "n-steps-over": (_set(rec, "n_steps", 10**9), "`n_steps` beyond the steps asked for"),
        "steps-to-all": (_set(rec, "steps_to_all", -3), "`steps_to_all` negative"),
        "kept-over": (_set(rec, "persistence.read", rec["persistence"]["frames"] + 1), "more frames read than counted"),
        "kept-negative": (_set(rec, "persistence.frames", -1), "a negative persistence count"),
        "e-over-one": (_set(rec, "E.top_down", [1.5] * n), "E above 1"),
        "bool-count": (_set(rec, "discovered", True), "a count that is `true`"),
        "huge-int": (_set(rec, "false_protoobjects", 10**400), "a 400-digit count"),
        "label-text": (_set(rec, "objects.0.label", "2"), "an object label that is text"),
        "touching-text": (_set(rec, "traces.touching", ["x"] * n), "contacts that are text"),
        "nan": (_set(rec, "timing.wall_s", float("nan")), "a NaN (not JSON)"),
        "deep": (b"[" * 300_000 + b"]" * 300_000, "a JSON array nested 300,000 deep"),
        "deep-inside": (
            _set(rec, "timing", {}).replace(b'"timing": {}', b'"timing": ' + b"[" * 5000 + b"]" * 5000),
            "a field nested 5,000 deep",
        ),
    }


def special_files(directory: Path) -> dict[str, tuple[Path, str]]:
    """Paths that are no regular file of data: a FIFO, a symlink to ``/dev/zero``, a folder, a file over
    every cap (sparse, 1 GB) and a dangling symlink, made in ``directory``."""
    directory.mkdir(parents=True, exist_ok=True)
    fifo = directory / "fifo"
    if not fifo.exists():
        os.mkfifo(fifo)
    zero = directory / "zero"
    if not zero.is_symlink():
        zero.symlink_to("/dev/zero")
    folder = directory / "folder"
    folder.mkdir(exist_ok=True)
    big = directory / "big"
    with open(big, "wb") as f:
        f.truncate(1 << 30)
    dangling = directory / "dangling"
    if not dangling.is_symlink():
        dangling.symlink_to(directory / "nothing-here")
    return {
        "fifo": (fifo, "a FIFO"),
        "dev-zero": (zero, "a symlink to /dev/zero"),
        "folder": (folder, "a folder"),
        "sparse-1gb": (big, "a 1 GB (sparse) file"),
        "dangling": (dangling, "a dangling symlink"),
    }


def _npz(arrays: dict[str, Any]) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def _declaring(name: str, shape: tuple[int, ...], dtype: str = "<f2") -> bytes:
    """A ``.npy`` header declaring ``shape`` of ``dtype`` followed by a few bytes (not the declared ones)."""
    header = repr({"descr": dtype, "fortran_order": False, "shape": shape}).encode()
    header += b" " * (63 - (len(header) + 10) % 64) + b"\n"
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", len(header)) + header + bytes(64)


def broken_frames(source: Path, bomb_bytes: int = 300 << 20) -> dict[str, tuple[bytes, str]]:
    """Broken copies of the genuine ``.frames.npz`` at ``source`` (``bomb_bytes``: what its bomb inflates to)."""
    with np.load(source) as z:
        arrays = {k: z[k] for k in z.files}
    raw = source.read_bytes()

    def edit(**changes: Any) -> bytes:
        return _npz({**arrays, **changes})

    def member(name: str, content: bytes) -> bytes:
        buffer = io.BytesIO()
        with zipfile.ZipFile(io.BytesIO(raw)) as src, zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as out:
            for n in src.namelist():
                out.writestr(n, content if n == name else src.read(n))
        return buffer.getvalue()

    bomb = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(raw)) as src, zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as out:
        for n in src.namelist():
            if n == "image.npy":
                with out.open(n, "w") as f:
                    f.write(_declaring("image", (1, 10_000, 10_000, 3), "|u1")[:-64])
                    for _ in range(bomb_bytes >> 20):
                        f.write(bytes(1 << 20))
            else:
                out.writestr(n, src.read(n))
    frames = len(arrays["step"])
    nan_table = np.full_like(arrays["table"], np.nan)
    nan_table[..., 9] = 1.0
    return {
        "truncated": (raw[: len(raw) // 2], "a `.frames.npz` cut short"),
        "garbage": (bytes(range(256)) * 8, "binary garbage"),
        "empty": (b"", "an empty file"),
        "missing-array": (_npz({k: v for k, v in arrays.items() if k != "table"}), "an array missing"),
        "step-0d": (edit(step=np.array(5)), "a 0-d `step`"),
        "declares-1e12": (
            member("pixel_self.npy", _declaring("pixel_self", (10**6, 10**3, 500))),
            "an array declaring 10^12 bytes",
        ),
        "object-dtype": (member("table.npy", _declaring("table", (1, 1, 10), "|O")), "an array of pickled objects"),
        "bomb": (bomb.getvalue(), f"a member inflating to {bomb_bytes >> 20} MB"),
        "shape-mismatch": (edit(image=arrays["image"][:, :-1]), "images of another size than the maps"),
        "nan-table": (edit(table=nan_table), "NaN protoobject rows marked valid"),
        "step-zero": (edit(step=np.zeros(frames, np.int64)), "frames of step 0"),
        "step-beyond": (edit(step=np.full(frames, 10**9)), "frames of steps beyond the run"),
        "frames-missing": (edit(**{k: v[:0] if v.ndim else v for k, v in arrays.items()}), "no frames at all"),
    }


def _zip_edit(source: Path, target: Path, edit: Callable[[dict[str, bytes]], Any], **info: Any) -> Path:
    with zipfile.ZipFile(source) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    edit(members)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, raw in members.items():
            archive.writestr(name, raw)
    patches = [(name, 6, 8, bits) for name, bits in info.get("flag_bits", {}).items()]
    patches += [(name, 8, 10, method) for name, method in info.get("methods", {}).items()]
    if patches:  # zipfile writes neither flags nor methods it cannot honour: patch both headers
        patched = bytearray(target.read_bytes())
        with zipfile.ZipFile(target) as archive:
            offsets = {i.filename: i.header_offset for i in archive.infolist()}
        for name, local, central, value in patches:
            struct.pack_into("<H", patched, offsets[name] + local, value)
            at = patched.find(b"PK\x01\x02")
            while at != -1:
                length = struct.unpack_from("<H", patched, at + 28)[0]
                if patched[at + 46 : at + 46 + length].decode() == name:
                    struct.pack_into("<H", patched, at + central, value)
                at = patched.find(b"PK\x01\x02", at + 4)
        target.write_bytes(bytes(patched))
    return target


def _data_edit(change: Callable[[dict[str, Any]], None], allow_nan: bool = True) -> Callable[[dict[str, bytes]], None]:
    def edit(members: dict[str, bytes]) -> None:
        data = json.loads(members["data"])
        change(data)
        members["data"] = json.dumps(data, allow_nan=allow_nan).encode()

    return edit


def _replace_data(data: dict[str, Any]) -> Callable[[dict[str, bytes]], None]:
    def edit(members: dict[str, bytes]) -> None:
        members["data"] = json.dumps(data, allow_nan=True).encode()

    return edit


def _payload_entry(marker: Path) -> dict[str, str]:
    return {
        ":type:": "<class 'NoneType'>",
        ":serialized:": base64.b64encode(pickle.dumps(_Payload(_touch(marker)))).decode(),
    }


def broken_models(source: Path, work: Path, marker: Path, bomb_bytes: int = 250 << 20) -> dict[str, tuple[Path, str]]:
    """Malformed copies of the genuine model zip ``source`` in ``work`` (``bomb_bytes``: each of the six
    members of zeros of the zip bomb)."""
    work.mkdir(parents=True, exist_ok=True)

    def meta(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
        return lambda d: d["selfdisc"].__setitem__(key, value)

    def reach(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
        return lambda d: d["selfdisc"]["reach"].__setitem__(key, value)

    def kwargs(arch: Any) -> Callable[[dict[str, Any]], None]:
        return lambda d: d.__setitem__("policy_kwargs", {"net_arch": arch})

    edits: dict[str, tuple[Callable[[dict[str, bytes]], None], str]] = {
        "net-arch-40000": (
            _data_edit(kwargs({"pi": [40000, 40000], "vf": [40000, 40000]})),
            "`net_arch [40000, 40000]`",
        ),
        "net-arch-3000": (_data_edit(kwargs([3000, 3000])), "`net_arch [3000, 3000]`"),
        "net-arch-negative": (_data_edit(kwargs([-5])), "`net_arch [-5]`"),
        "net-arch-text": (_data_edit(kwargs(["wide"])), '`net_arch ["wide"]`'),
        "timesteps-inf": (_data_edit(lambda d: d.update(num_timesteps=float("inf"))), "`num_timesteps` Infinity"),
        "timesteps-list": (_data_edit(lambda d: d.update(num_timesteps=[1])), "`num_timesteps [1]`"),
        "timesteps-negative": (_data_edit(lambda d: d.update(num_timesteps=-1e12)), "`num_timesteps -1e12`"),
        "payload-in-reach": (
            _data_edit(meta("reach", _payload_entry(marker))),
            "a pickled payload as `selfdisc.reach`",
        ),
        "payload-deeper": (
            _data_edit(reach("rest", [_payload_entry(marker)])),
            "a pickled payload inside `selfdisc.reach.rest`",
        ),
        "travel-speed-nan": (_data_edit(reach("travel_speed", float("nan"))), "`reach.travel_speed` NaN"),
        "travel-speed-text": (_data_edit(reach("travel_speed", "fast")), '`reach.travel_speed "fast"`'),
        "rest-short": (_data_edit(reach("rest", [0.3])), "`reach.rest` of one number"),
        "repeat-zero": (_data_edit(meta("action_repeat", 0)), "`action_repeat 0`"),
        "keys-text": (_data_edit(meta("observation_keys", "objects")), "`observation_keys` a string"),
        "meta-list": (_data_edit(lambda d: d.update(selfdisc=[1])), "`selfdisc` a list"),
        "data-deep": (
            lambda m: m.update(data=b'{"a": ' + b"[" * 200_000 + b"]" * 200_000 + b"}"),
            "a `data` JSON nested 200,000 deep",
        ),
        "data-not-utf8": (lambda m: m.update(data=b"\xff" * 10), "a `data` not UTF-8"),
        "pth-legacy": (lambda m: m.update({"policy.pth": pickle.dumps({"x": 1})}), "`policy.pth` a plain pickle"),
    }
    out: dict[str, tuple[Path, str]] = {}
    for name, (edit, what) in edits.items():
        out[name] = (_zip_edit(source, work / f"{name}.zip", edit), what)
    out["encrypted"] = (
        _zip_edit(source, work / "encrypted.zip", lambda m: None, flag_bits={"data": 0x1}),
        "an encrypted `data` member",
    )
    out["method-99"] = (
        _zip_edit(source, work / "method-99.zip", lambda m: None, methods={"data": 99}),
        "a member of compression method 99",
    )
    bomb = work / "bomb.zip"
    with zipfile.ZipFile(source) as src, zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as archive:
        for name in src.namelist():
            archive.writestr(name, src.read(name))
        for i in range(6):
            with archive.open(f"zeros{i}.pth", "w") as f:
                for _ in range(bomb_bytes >> 20):
                    f.write(bytes(1 << 20))
    out["bomb"] = (bomb, f"a zip of six {bomb_bytes >> 20} MB members of zeros")
    garbage = work / "garbage.zip"
    garbage.write_bytes(b"PK\x03\x04" + bytes(100))
    out["garbage"] = (garbage, "a zip header and zeros")
    return out


def broken_checkpoints(source: Path, work: Path) -> dict[str, tuple[Path, str]]:
    """Copies of the checkpoint ``source`` (a model of `selfdisc train` with its settings) whose numbers
    do not fit the run that made it."""
    work.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(source) as archive:
        data = json.loads(archive.read("data"))
    action = data["selfdisc"]["action"]

    def set_config(key: str, value: Any) -> Callable[[dict[str, Any]], None]:
        return lambda d: d["selfdisc"][action].__setitem__(key, value)

    edits: dict[str, tuple[Callable[[dict[str, Any]], None], str]] = {
        "timesteps-negative": (lambda d: d.update(num_timesteps=-(10**12)), "`num_timesteps = -10^12`"),
        "timesteps-float": (lambda d: d.update(num_timesteps=-1e12), "`num_timesteps = -1e12`"),
        "timesteps-inf": (lambda d: d.update(num_timesteps=float("inf")), "`num_timesteps` Infinity"),
        "timesteps-huge": (lambda d: d.update(num_timesteps=10**30), "`num_timesteps = 10^30`"),
        "episodes-over": (lambda d: d.update(_episode_num=d["num_timesteps"] + 1), "more episodes than steps"),
        "n-updates-text": (lambda d: d.update(_n_updates="many"), '`_n_updates "many"`'),
        "learning-rate": (lambda d: d.update(learning_rate=0.5), "another `learning_rate` than the run's"),
        "learning-rate-nan": (lambda d: d.update(learning_rate=float("nan")), "`learning_rate` NaN"),
        "repeat-other": (
            lambda d: d["selfdisc"].update(action_repeat=d["selfdisc"]["action_repeat"] + 7),
            "another `action_repeat`",
        ),
        "keys-other": (lambda d: d["selfdisc"].update(observation_keys=["objects"]), "other observed keys"),
    }
    if data["selfdisc"].get(action):
        edits["config-other"] = (set_config("max_frames", 7), f"another `{action}.max_frames`")
        edits["config-nan"] = (set_config("max_frames", float("nan")), f"`{action}.max_frames` NaN")
    return {
        name: (_zip_edit(source, work / f"{name}.zip", _data_edit(change)), what)
        for name, (change, what) in edits.items()
    }


# ---------------------------------------------------------------------------------------------- the harness
#: Values a random mutation puts in a field: wrong types, out-of-range and non-finite numbers, deep nests.
HOSTILE_VALUES: list[Any] = [
    None, True, False, -1, 0, 1, 10**30, -10**12, -1e12, 1.5, 0.5, "x", "", [], {}, ["x"], [[[[1]]]],
    2**63, float("inf"), float("-inf"), float("nan"), [-1, -1, -1], {"a": None}, "9" * 400,
]  # fmt: skip


def _paths(value: Any, prefix: tuple[Any, ...] = (), limit: int = 5000) -> list[tuple[Any, ...]]:
    """Every path to a value inside ``value`` (dict keys, list indices), breadth first, at most ``limit``."""
    out: list[tuple[Any, ...]] = []
    queue = [(prefix, value)]
    while queue and len(out) < limit:
        path, item = queue.pop(0)
        out.append(path)
        if isinstance(item, dict):
            queue.extend(((*path, k), v) for k, v in item.items())
        elif isinstance(item, list):
            queue.extend(((*path, i), v) for i, v in enumerate(item[:20]))
    return out


def mutate_json(value: Any, rng: np.random.Generator, skip: tuple[str, ...] = ()) -> Any:
    """A deep copy of ``value`` with one random field replaced by a hostile value, removed, or its list
    cut; paths starting with a key of ``skip`` are left alone."""
    out = copy.deepcopy(value)
    paths = [p for p in _paths(out) if p and p[0] not in skip]
    path = paths[int(rng.integers(len(paths)))]
    parent: Any = out
    for key in path[:-1]:
        parent = parent[key]
    key = path[-1]
    action = rng.integers(4)
    if action == 0 and isinstance(parent, dict):
        del parent[key]
    elif action == 1 and isinstance(parent[key], list) and parent[key]:
        parent[key] = parent[key][: int(rng.integers(len(parent[key])))]
    else:
        parent[key] = copy.deepcopy(HOSTILE_VALUES[int(rng.integers(len(HOSTILE_VALUES)))])
    return out


def flip_bytes(raw: bytes, rng: np.random.Generator) -> bytes:
    """``raw`` with a few random bytes changed, or cut at a random point."""
    data = bytearray(raw)
    if rng.random() < 0.3:
        return bytes(data[: int(rng.integers(len(data)))])
    for _ in range(int(rng.integers(1, 8))):
        data[int(rng.integers(len(data)))] = int(rng.integers(256))
    return bytes(data)


class Case:
    """One input tried: its kind, name, the call, and whether the input is broken for sure (then taking
    it as good is a silent mix) or may be good (a random variation: a named refusal or a good result)."""

    def __init__(self, kind: str, name: str, call: Callable[[], str], broken: bool = True) -> None:
        self.kind, self.name, self.call, self.broken = kind, name, call, broken


class Refused(Exception):
    """The input was refused as promised: a one-line message naming it."""


def _named(call: Callable[[], Any], label: str, errors: tuple[type[BaseException], ...] = (ValueError,)) -> str:
    """Run ``call``: "accepted" when it returns; `Refused` when it raises one of ``errors`` in one line
    naming ``label``; any other exception (or an unnamed refusal) propagates as a traceback would."""
    try:
        call()
    except errors as error:
        text = str(error)
        if label in text and "\n" not in text.strip():
            raise Refused(text) from None
        raise AssertionError(f"refused without naming {label!r} in one line: {text[:200]}") from error
    return "accepted"


def _warned(call: Callable[[], Any], label: str) -> str:
    """Run a record read: `Refused` when it gives None with a `RecordWarning` naming ``label``."""
    import warnings

    from selfdisc_gym.agents.evaluation.records import RecordWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = call()
    named = [str(w.message) for w in caught if w.category is RecordWarning and label in str(w.message)]
    if result is None and named:
        raise Refused(named[0])
    if result is None:
        raise AssertionError(f"not used, but no warning naming {label!r}")
    return "accepted"


def _record_oracle(rec: dict[str, Any]) -> None:
    """An accepted record must make a report whose numbers are possible (else: a silent mix)."""
    from selfdisc_gym.agents.evaluation import report

    settings = {"command": "selfdisc eval", "scenes": [rec["scene"]], "seeds": [rec["seed"]], "steps": 1}
    results = report.aggregate([rec], [], {"naive": [rec]}, settings)
    d = results["discovery"]
    if not 0 <= d["discovered"] <= d["total"] or d["false"] < 0:
        raise MixError(f"a report of {d['discovered']} of {d['total']} discovered, {d['false']} false")


class MixError(Exception):
    """A broken input was taken as good."""


#: The input kinds of the harness, in the table's order.
KINDS = (
    "run record", "frames file", "model file", "checkpoint", "scene file", "notes", "env action", "env lifetime",
    "wrapper image", "cli option",
)  # fmt: skip


def build_cases(
    work: Path, genuine: Path, random: int, seed: int, bomb_bytes: int, kinds: tuple[str, ...] = KINDS
) -> list[Case]:
    """Every input of docs/RELIABILITY.md's fuzz table: built on purpose, then ``random`` variations of each
    genuine file per kind. ``genuine``: an evaluation's output folder (its first run keeps frames)."""
    from selfdisc_gym.agents.evaluation.records import RESUME_KEYS, frames_path, load_record
    from selfdisc_gym.agents.policies import shipped_model

    rng = np.random.default_rng(seed)

    def wanted(kind: str) -> bool:
        return kind in kinds

    cases: list[Case] = []
    good = genuine / "runs" / "paper-1__s0__naive.json"
    rec = json.loads(good.read_text())
    expect = {k: rec[k] for k in RESUME_KEYS}

    def record(path: Path, frames: bool = False, oracle: bool = False) -> Callable[[], str]:
        def call() -> str:
            result = _warned(lambda: load_record(str(path), expect, frames), path.name[: -len(".json")])
            if oracle:
                _record_oracle(json.loads(path.read_text()))
            return result

        return call

    if wanted("run record"):
        records = work / "records"
        records.mkdir(parents=True, exist_ok=True)
        built = {**broken_records(expect), **made_up_records(rec)}
        built["other-settings"] = (json.dumps({**rec, "steps_requested": rec["steps_requested"] * 2}).encode(), "")
        for name, (content, _what) in built.items():
            path = records / f"{name}.json"
            path.write_bytes(content)
            cases.append(Case("run record", name, record(path)))
        for name, (path, _what) in special_files(work / "special").items():
            cases.append(Case("run record", name, record(path)))
        for i in range(random):
            path = records / f"random-{i}.json"
            if i % 4 == 0:
                path.write_bytes(flip_bytes(good.read_bytes(), rng))
            else:
                path.write_text(json.dumps(mutate_json(rec, rng, skip=tuple(RESUME_KEYS)), allow_nan=True))
            cases.append(Case("run record", f"random-{i}", record(path, oracle=True), broken=False))

    if wanted("frames file"):
        frames_dir = work / "frames"
        frames_dir.mkdir(exist_ok=True)
        npz = Path(frames_path(str(good)))

        def with_frames(name: str, content: bytes) -> Path:
            path = frames_dir / f"{name}.json"
            path.write_bytes(good.read_bytes())
            Path(frames_path(str(path))).write_bytes(content)
            return path

        for name, (content, _what) in broken_frames(npz, bomb_bytes).items():
            path = with_frames(name, content)
            cases.append(Case("frames file", name, record(path, frames=True)))
        with np.load(npz) as z:
            arrays = {k: z[k] for k in z.files}
        for i in range(random):
            if i % 2 == 0:
                content = flip_bytes(npz.read_bytes(), rng)
            else:
                name = sorted(arrays)[int(rng.integers(len(arrays)))]
                a = arrays[name]
                variants = [
                    a.reshape(-1),
                    a[:1] if a.ndim else a.reshape(1),
                    np.full_like(a, np.nan, dtype=np.float64),
                    a.astype(np.int8),
                    np.array(3),
                ]
                content = _npz({**arrays, name: variants[int(rng.integers(len(variants)))]})
            path = with_frames(f"random-{i}", content)
            cases.append(Case("frames file", f"random-{i}", record(path, frames=True), broken=False))

    if wanted("model file"):
        models = work / "models"
        marker = work / "payload-ran"
        shipped = Path(shipped_model("ppo-reach"))

        def model(path: Path, act: bool = False) -> Callable[[], str]:
            def call() -> str:
                from selfdisc_gym.agents.evaluation.evaluate import make_env
                from selfdisc_gym.agents.policies.learned import load_policy

                env = make_env(20)
                try:
                    loaded: list[Any] = []
                    result = _named(lambda: loaded.append(load_policy(path, env)), str(path))
                    if act and loaded:
                        obs, _ = env.reset(seed=0, options={"scene": "paper-1"})
                        if not np.isfinite(loaded[0](obs)).all():
                            raise MixError("a loaded policy's action is not finite")
                finally:
                    env.close()
                if marker.exists():
                    raise MixError("a payload from the file ran")
                return result

            return call

        hostile_models = broken_models(shipped, models, marker, bomb_bytes)
        hostile_models["extra-entry"] = (model_with_extra_entry(shipped, models / "extra.zip", marker), "")
        for name, (path, _what) in hostile_models.items():
            cases.append(Case("model file", name, model(path)))
        hidden = model_with_hidden_payload(shipped, models / "hidden.zip", marker)
        cases.append(Case("model file", "hidden-payload", model(hidden, act=True), broken=False))
        with zipfile.ZipFile(shipped) as archive:
            data = json.loads(archive.read("data"))
        plain = {k: v for k, v in data.items() if not (isinstance(v, dict) and ":serialized:" in v)}
        for i in range(random):
            path = models / f"random-{i}.zip"
            if i % 4 == 0:
                path.write_bytes(flip_bytes(shipped.read_bytes(), rng))
            else:
                changed = {**data, **mutate_json(plain, rng)}
                _zip_edit(shipped, path, _replace_data(changed))
            cases.append(Case("model file", f"random-{i}", model(path, act=True), broken=False))

    if wanted("checkpoint"):
        checkpoint = Path(shipped_model("slot-clone"))

        def recorded_settings() -> Any:
            import dataclasses

            from selfdisc_gym.agents.training.settings import TrainSettings

            def tuples(value: Any) -> Any:
                return tuple(tuples(v) for v in value) if isinstance(value, list) else value

            with zipfile.ZipFile(checkpoint) as archive:
                recorded = json.loads(archive.read("data"))["selfdisc"]["settings"]
            names = {f.name for f in dataclasses.fields(TrainSettings)}
            settings = TrainSettings(**{k: tuples(v) for k, v in recorded.items() if k in names})
            return dataclasses.replace(settings, timesteps=2000)

        def resume(path: Path) -> Callable[[], str]:
            def call() -> str:
                from selfdisc_gym.agents.training.train import resumable

                settings = recorded_settings()
                return _named(lambda: resumable(path, settings), str(path))

            return call

        for name, (path, _what) in broken_checkpoints(checkpoint, work / "checkpoints").items():
            cases.append(Case("checkpoint", name, resume(path)))
        with zipfile.ZipFile(checkpoint) as archive:
            cdata = json.loads(archive.read("data"))
        counters = {k: cdata[k] for k in ("num_timesteps", "_episode_num", "_n_updates", "learning_rate", "n_steps")}
        for i in range(random):
            path = work / "checkpoints" / f"random-{i}.zip"
            part = {"selfdisc": {k: v for k, v in cdata["selfdisc"].items() if k != "settings"}, **counters}
            changed = {**cdata, **mutate_json(part, rng)}
            changed["selfdisc"] = (
                {**cdata["selfdisc"], **changed["selfdisc"]}
                if isinstance(changed.get("selfdisc"), dict)
                else changed.get("selfdisc")
            )
            _zip_edit(checkpoint, path, _replace_data(changed))
            cases.append(Case("checkpoint", f"random-{i}", resume(path), broken=False))

    if wanted("scene file"):
        scenes_dir = work / "scenes"
        scenes_dir.mkdir(exist_ok=True)
        from selfdisc_gym.scenes import scene_specs

        valid_scene = {"mine": scene_specs("paper-1")}

        def scene_file(path: Path) -> Callable[[], str]:
            def call() -> str:
                from selfdisc_gym.scene_files import load_scene_file

                return _named(lambda: load_scene_file(path), str(path))

            return call

        scene_built = {
            "deep": b"[" * 300_000 + b"]" * 300_000,
            "nan-mass": json.dumps({"mine": [{**valid_scene["mine"][0], "mass": float("nan")}]}).encode(),
            "tiny-mass": json.dumps({"mine": [{**valid_scene["mine"][0], "mass": 5e-324}]}).encode(),
            "huge-size": json.dumps({"mine": [{**valid_scene["mine"][0], "size": [1e9, 1, 1]}]}).encode(),
            "duplicate": b'{"a": [], "a": []}',
            "binary": bytes(range(256)),
        }
        for name, content in scene_built.items():
            path = scenes_dir / f"{name}.json"
            path.write_bytes(content)
            cases.append(Case("scene file", name, scene_file(path)))
        for name, (path, _what) in special_files(work / "special").items():
            cases.append(Case("scene file", name, scene_file(path)))
        for i in range(random):
            path = scenes_dir / f"random-{i}.json"
            path.write_text(json.dumps(mutate_json(valid_scene, rng), allow_nan=True))
            cases.append(Case("scene file", f"random-{i}", scene_file(path), broken=False))

    if wanted("notes"):

        def notes(path: Path) -> Callable[[], str]:
            def call() -> str:
                from selfdisc_gym.agents.evaluation.evaluate import MAX_NOTES_BYTES

                from selfdisc_gym.files import read_text

                return _named(lambda: read_text(path, MAX_NOTES_BYTES, f"--notes {path}"), str(path))

            return call

        binary = work / "notes.md"
        binary.write_bytes(bytes(range(256)))
        cases.append(Case("notes", "binary", notes(binary)))
        for name, (path, _what) in special_files(work / "special").items():
            cases.append(Case("notes", name, notes(path)))

    if wanted("env action"):

        def act(action: Any, real: bool) -> Callable[[], str]:
            def call() -> str:
                from selfdisc_gym.env import SelfDiscoverEnv

                env = SelfDiscoverEnv()
                try:
                    env.reset(seed=0)
                    return _named(lambda: env.step(action), "action must")
                finally:
                    env.close()

            return call

        actions: dict[str, tuple[Any, bool]] = {
            "strings": (["0.5"] * 6, False),
            "complex": (np.full(6, 0.5 + 1j), False),
            "bools": ([True] * 6, False),
            "objects": (np.array([object()] * 6), False),
            "nan": (np.full(6, np.nan), False),
            "shape": (np.zeros(7), False),
            "nested": ([[0.1]] * 6, False),
        }
        for i in range(random):
            actions[f"random-{i}"] = (HOSTILE_VALUES[int(rng.integers(len(HOSTILE_VALUES)))], False)
        for name, (action, _real) in actions.items():
            cases.append(Case("env action", name, act(action, _real), broken=not name.startswith("random")))

    if wanted("env lifetime"):

        def closed() -> str:
            from selfdisc_gym.env import SelfDiscoverEnv

            env = SelfDiscoverEnv()
            env.close()
            return _named(lambda: env.reset(seed=0), "after close()", (RuntimeError,))

        cases.append(Case("env lifetime", "reset-after-close", closed))

    if wanted("wrapper image"):

        def small_image(h: int, w: int) -> Callable[[], str]:
            def call() -> str:
                import gymnasium as gym
                from gymnasium import spaces
                from selfdisc_gym.wrappers import SelfPerception

                class Tiny(gym.Env):
                    observation_space = spaces.Dict(
                        {"image": spaces.Box(0, 255, (h, w, 3), np.uint8), "joint_vel": spaces.Box(-1, 1, (6,))}
                    )
                    action_space = spaces.Box(-1, 1, (6,))

                sensors = {"image": "image", "motion": "joint_vel"}
                return _named(lambda: SelfPerception(Tiny(), sensors=sensors), "sensor 'image'")

            return call

        for h, w in ((0, 0), (1, 1), (2, 3), (4, 100), (1, 1000)):
            cases.append(Case("wrapper image", f"{w}x{h}", small_image(h, w)))

    if wanted("cli option"):

        def option(args: list[str], label: str) -> Callable[[], str]:
            def call() -> str:
                from selfdisc_gym.agents import cli

                return _named(lambda: cli.main([*args, "--out", str(work / "cli"), "--no-progress"]), label)

            return call

        cases.append(Case("cli option", "hp-bogus", option(["train", "--hp", "bogus_key=1"], "--hp")))
        cases.append(Case("cli option", "hp-policy", option(["train", "--hp", "policy='x'"], "--hp")))
    return cases


def _status_memory() -> tuple[float, float]:
    """(VmRSS, VmHWM) of this process in MB, from /proc (0, 0 where there is none)."""
    try:
        fields = dict(line.split(":", 1) for line in Path("/proc/self/status").read_text().splitlines())
    except OSError:
        return 0.0, 0.0
    return float(fields["VmRSS"].split()[0]) / 1024, float(fields["VmHWM"].split()[0]) / 1024


def try_case(case: Case) -> tuple[str, str]:
    """Try ``case`` here: ("refused" | "accepted" | "traceback" | "mix", what happened)."""
    import traceback

    try:
        outcome, detail = case.call(), ""
        if case.broken and outcome == "accepted":
            return "mix", "a broken input taken as good"
        return outcome, detail
    except Refused as refusal:
        return "refused", str(refusal)
    except MixError as mix:
        return "mix", str(mix)
    except BaseException as error:  # what the project promises never to show
        return "traceback", "".join(traceback.format_exception_only(error)).strip()[-300:]


def run_case(case: Case, timeout: float) -> dict[str, Any]:
    """Try ``case`` in a child forked from this process, bounded by ``timeout`` seconds: its outcome
    ("refused", "accepted", "traceback", "mix", "hang") and its peak memory above its start (MB)."""
    import signal
    import time

    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: reset the high-water mark, run, report, leave without cleanup
        os.close(read_end)
        try:
            Path("/proc/self/clear_refs").write_text("5")
        except OSError:
            pass
        start, _ = _status_memory()
        outcome, detail = try_case(case)
        _, peak = _status_memory()
        os.write(write_end, json.dumps({"outcome": outcome, "detail": detail, "peak": peak - start}).encode())
        os._exit(0)
    os.close(write_end)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        done, _status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.01)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        os.close(read_end)
        return {"outcome": "hang", "detail": f"still running after {timeout:.0f} s", "peak": 0.0}
    with os.fdopen(read_end, "rb") as pipe:
        raw = pipe.read()
    return json.loads(raw) if raw else {"outcome": "traceback", "detail": "the child died", "peak": 0.0}


def fuzz_table(results: list[tuple[Case, dict[str, Any]]], limit_mb: float) -> str:
    """The table of docs/RELIABILITY.md: per input kind, tried, tracebacks, hangs, peak memory, silent mixes."""
    rows = ["| input kind | tried | tracebacks | hangs | peak memory over the limit | silent mixes | largest peak |"]
    rows.append("|---|---|---|---|---|---|---|")
    kinds = list(dict.fromkeys(case.kind for case, _ in results))
    for kind in kinds:
        mine = [r for c, r in results if c.kind == kind]
        count = {o: sum(r["outcome"] == o for r in mine) for o in ("traceback", "hang", "mix")}
        over = sum(r["peak"] > limit_mb for r in mine)
        peak = max(r["peak"] for r in mine)
        rows.append(
            f"| {kind} | {len(mine)} | {count['traceback']} | {count['hang']} | {over} | {count['mix']} | {peak:.0f} MB |"
        )
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    import argparse
    import subprocess
    import sys
    import tempfile
    import time

    parser = argparse.ArgumentParser(description="Try every hostile input; write docs/RELIABILITY.md's fuzz table.")
    parser.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "RELIABILITY.md"))
    parser.add_argument("--random", type=int, default=40, help="random variations per input kind")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds an input may take")
    parser.add_argument("--memory", type=float, default=300.0, help="MB an input may take above its start")
    parser.add_argument("--bomb-mb", type=int, default=250, help="each member of the zip bombs (MB)")
    args = parser.parse_args(argv)
    import torch

    torch.set_num_threads(1)  # no thread pool forked into the children
    import selfdisc_gym.agents.evaluation.report  # noqa: F401  (imported once, before the forks)
    import stable_baselines3  # noqa: F401

    with tempfile.TemporaryDirectory(prefix="selfdisc-fuzz-") as tmp:
        work = Path(tmp)
        genuine = work / "genuine"
        eval_args = ["eval", "--out", str(genuine), "--scenes", "paper-1", "--seeds", "1", "--steps", "30"]
        subprocess.run(
            [sys.executable, "-m", "selfdisc_gym", *eval_args, "--no-illusion"], check=True, capture_output=True
        )
        cases = build_cases(work, genuine, args.random, args.seed, args.bomb_mb << 20)
        results = []
        for i, case in enumerate(cases, 1):
            t0 = time.perf_counter()
            result = run_case(case, args.timeout)
            results.append((case, result))
            bad = result["outcome"] in ("traceback", "hang", "mix") or result["peak"] > args.memory
            flag = "NO " if bad else "ok "
            print(
                f"[{i}/{len(cases)}] {flag}{case.kind}: {case.name}: {result['outcome']} ({time.perf_counter() - t0:.1f} s, {result['peak']:.0f} MB) {result['detail'][:160] if bad else ''}",
                flush=True,
            )
    table = fuzz_table(results, args.memory)
    command = f"python scripts/hostile_inputs.py --random {args.random} --seed {args.seed}"
    section = (
        f"<!-- fuzz -->\n{table}\n\nWritten by `{command}` (each input in a child process of its own, at most "
        f"{args.timeout:.0f} s and {args.memory:.0f} MB above the child's start; zip bombs of {args.bomb_mb} MB "
        "members).\n<!-- /fuzz -->"
    )
    doc = Path(args.out).read_text()
    if "<!-- fuzz -->" in doc:
        doc = doc.split("<!-- fuzz -->")[0] + section + doc.split("<!-- /fuzz -->")[1]
    else:
        doc = doc.replace("<!-- table -->", f"{section}\n\n<!-- table -->", 1)
    from selfdisc_gym.agents.storage import write_text

    write_text(args.out, doc)
    bad = [r for _, r in results if r["outcome"] in ("traceback", "hang", "mix") or r["peak"] > args.memory]
    print(f"wrote {args.out}: {len(results)} inputs, {len(bad)} not as promised")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
