"""Hostile and broken inputs, built on purpose: model zips that would run code, broken run records.

Used by ``tests/agents/`` and ``scripts/reliability.py``. Every payload here only creates a marker
file (its path is given), so a test can tell whether anything from a file was executed.
"""

from __future__ import annotations

import base64
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any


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
