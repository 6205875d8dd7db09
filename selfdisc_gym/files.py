"""Reading a user's file as data, within bounds: `read_bytes`, `loads_json`, `read_json`.

The one reader of every file the project takes from a user or from a former run: scene files
(``scene_files.py``), run records and their frames (``agents/evaluation/records.py``), the report's
notes (``selfdisc eval --notes``) and model files (``agents/policies/model_file.py``).

- Only a regular file is read: a FIFO, a device (``/dev/zero``), a socket or a folder is refused, and a
  symlink is followed to what it names and judged by that. The file is opened without blocking, so a
  FIFO never hangs the reader.
- At most ``limit`` bytes are read, whatever the file's size says (a file that grows while it is read
  is refused too).
- JSON is nested at most `MAX_JSON_DEPTH` levels, checked on the text before it is parsed (so a
  300,000-deep ``[[[...`` costs one linear scan, not a recursion); ``NaN`` and ``Infinity`` are refused
  unless asked for, and so are duplicate keys.

Every failure is a ValueError whose message starts with the ``label`` given (the file, usually with
the option or field that named it) and says what is wrong, in one line.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
from typing import Any

import numpy as np

#: Deepest nesting of arrays and objects in any JSON read (the project's files nest at most 6 deep).
MAX_JSON_DEPTH = 64
_STRING = re.compile(rb'"[^"]*"')
_BRACKETS = bytes(range(256)).translate(None, b"[]{}")
_CHUNK = 1 << 20


def read_bytes(path: str | os.PathLike[str], limit: int, label: str) -> bytes:
    """The whole content of the regular file at ``path``, at most ``limit`` bytes.

    Raises:
        ValueError: no such file, not a regular file, unreadable, or over ``limit`` bytes; the message
            starts with ``label``.
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        raise ValueError(f"{label}: no such file") from None
    except OSError as error:
        raise ValueError(f"{label}: cannot open it ({error.strerror or error})") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ValueError(f"{label}: not a regular file ({_kind(info.st_mode)}); expected a file of data")
        if info.st_size > limit:
            raise ValueError(f"{label}: {info.st_size} bytes; such a file holds at most {limit} bytes")
        chunks = []
        left = limit + 1
        while left > 0:
            try:
                chunk = os.read(fd, min(left, _CHUNK))
            except OSError as error:
                if error.errno == errno.EAGAIN:
                    raise ValueError(f"{label}: cannot be read without waiting; expected a file of data") from None
                raise ValueError(f"{label}: cannot read it ({error.strerror or error})") from None
            if not chunk:
                break
            chunks.append(chunk)
            left -= len(chunk)
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if len(data) > limit:
        raise ValueError(f"{label}: grew while read; such a file holds at most {limit} bytes")
    return data


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISFIFO, "a FIFO"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return name
    return "not a regular file"


def json_depth(raw: bytes) -> int:
    """How deep the arrays and objects of the JSON text ``raw`` nest (its brackets outside strings).

    Linear in ``len(raw)``: escaped backslashes and quotes are dropped, then strings, then everything
    but brackets, and the running depth is summed in chunks.
    """
    text = _STRING.sub(b"", raw.replace(b"\\\\", b"").replace(b'\\"', b""))
    brackets = text.translate(None, _BRACKETS)
    depth = deepest = 0
    for start in range(0, len(brackets), _CHUNK):
        codes = np.frombuffer(brackets, np.uint8, count=min(_CHUNK, len(brackets) - start), offset=start)
        steps = np.where((codes == ord("[")) | (codes == ord("{")), 1, -1).astype(np.int64)
        running = depth + np.cumsum(steps)
        deepest = max(deepest, int(running.max()))
        depth = int(running[-1])
    return deepest


def _no_duplicates(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise ValueError(f"duplicate key {key!r}")
        out[key] = value
    return out


def _no_constant(value: str) -> Any:
    raise ValueError(f"{value} is not a number JSON allows")


def loads_json(raw: bytes | str, label: str, *, allow_nan: bool = False, max_depth: int = MAX_JSON_DEPTH) -> Any:
    """The JSON value of ``raw`` (UTF-8; a leading BOM is allowed), nested at most ``max_depth`` deep.

    Raises:
        ValueError: not UTF-8, not JSON, nested deeper, a duplicate key, or (unless ``allow_nan``)
            ``NaN`` / ``Infinity``; the message starts with ``label``.
    """
    data = raw.encode("utf-8") if isinstance(raw, str) else raw
    depth = json_depth(data)
    if depth > max_depth:
        raise ValueError(f"{label}: not valid JSON here: nested {depth} levels deep, at most {max_depth} allowed")
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ValueError(f"{label}: not UTF-8 text (byte {error.start})") from None
    hooks: dict[str, Any] = {"object_pairs_hook": _no_duplicates}
    if not allow_nan:
        hooks["parse_constant"] = _no_constant
    try:
        return json.loads(text, **hooks)
    except json.JSONDecodeError as error:
        raise ValueError(f"{label}: not valid JSON: {error.msg} at line {error.lineno}, column {error.colno}") from None
    except RecursionError:  # unreachable after the depth check; kept so that no JSON ends in a traceback
        raise ValueError(f"{label}: JSON nested too deeply") from None
    except ValueError as error:  # from the hooks: NaN / Infinity, a duplicate key
        raise ValueError(f"{label}: not valid JSON: {error}") from None


def read_json(
    path: str | os.PathLike[str],
    limit: int,
    label: str,
    *,
    allow_nan: bool = False,
    max_depth: int = MAX_JSON_DEPTH,
) -> Any:
    """`loads_json` of `read_bytes` (a regular file of at most ``limit`` bytes)."""
    return loads_json(read_bytes(path, limit, label), label, allow_nan=allow_nan, max_depth=max_depth)


def read_text(path: str | os.PathLike[str], limit: int, label: str) -> str:
    """The UTF-8 text of the regular file at ``path`` (at most ``limit`` bytes; a BOM is dropped)."""
    try:
        return read_bytes(path, limit, label).decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ValueError(f"{label}: not UTF-8 text (byte {error.start})") from None
