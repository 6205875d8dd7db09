"""Hostile and broken inputs, built on purpose: run records, frames files, model zips, checkpoints.

Used by ``tests/agents/``, ``scripts/reliability.py`` and ``scripts/fuzz_inputs.py`` (which tries
them all, with random variations of its own, and writes the table of docs/RELIABILITY.md). Every
payload here only creates a marker file (its path is given), so a test can tell whether anything from a
file was executed. The builders take a genuine record, frames file or model and return broken copies:
``name -> (content or path, what it stands for)``.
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
    n = len(arrays["step"])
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
        "step-zero": (edit(step=np.zeros(n, np.int64)), "frames of step 0"),
        "step-beyond": (edit(step=np.full(n, 10**9)), "frames of steps beyond the run"),
        "frames-missing": (edit(**{k: v[:0] if v.ndim else v for k, v in arrays.items()}), "no frames at all"),
    }


def _zip_edit(source: Path, target: Path, edit: Callable[[dict[str, bytes]], None], **info: Any) -> Path:
    with zipfile.ZipFile(source) as archive:
        members = {name: archive.read(name) for name in archive.namelist()}
    edit(members)
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, raw in members.items():
            archive.writestr(name, raw)
    patches = [(name, 6, 8, bits) for name, bits in info.get("flag_bits", {}).items()]
    patches += [(name, 8, 10, method) for name, method in info.get("methods", {}).items()]
    if patches:  # zipfile writes neither flags nor methods it cannot honour: patch both headers
        raw = bytearray(target.read_bytes())
        with zipfile.ZipFile(target) as archive:
            offsets = {i.filename: i.header_offset for i in archive.infolist()}
        for name, local, central, value in patches:
            struct.pack_into("<H", raw, offsets[name] + local, value)
            at = raw.find(b"PK\x01\x02")
            while at != -1:
                length = struct.unpack_from("<H", raw, at + 28)[0]
                if raw[at + 46 : at + 46 + length].decode() == name:
                    struct.pack_into("<H", raw, at + central, value)
                at = raw.find(b"PK\x01\x02", at + 4)
        target.write_bytes(bytes(raw))
    return target


def _data_edit(change: Callable[[dict[str, Any]], None], allow_nan: bool = True) -> Callable[[dict[str, bytes]], None]:
    def edit(members: dict[str, bytes]) -> None:
        data = json.loads(members["data"])
        change(data)
        members["data"] = json.dumps(data, allow_nan=allow_nan).encode()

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
