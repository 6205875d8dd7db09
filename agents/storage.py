"""Writing and reading result files safely: every write is atomic, every name stays inside its folder.

A write goes to a temporary file beside the target (same folder, so the same file system), is flushed
and fsynced, then renamed over the target with `os.replace`; the folder is fsynced too where the
platform allows. A reader therefore sees the old file or the new one, never a truncated mix, whatever
interrupts the write (Ctrl-C, a crash, a full disk). A failed write removes its temporary file and
leaves the old target untouched.

- `atomic_path(path)`: a context manager yielding the temporary path, for writers that take a path
  (matplotlib, numpy, Stable-Baselines3); on success it is fsynced and renamed over ``path``.
- `write_bytes`, `write_text`, `write_json`, `write_npz`, `save_figure`, `save_model`: the common cases.
- `inside(directory, name, what)`: ``directory / name`` after checking that ``name`` stays inside
  ``directory`` (no absolute path, no ``..`` out of it, no symlink escape); raises ValueError naming
  ``what`` (the option) otherwise.
- `owned(directory, what)`: a context manager holding ``directory`` for this process alone (a lock
  file, ``.selfdisc.lock``); another process that asks for it meanwhile is refused with this one's pid.
- `remove_stale(directory)`: removes the temporary files that a killed write left in ``directory``
  (safe only while the folder is `owned`: no other writer is at work there).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import stat
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

StrPath = str | os.PathLike[str]


def _fsync_dir(directory: Path) -> None:
    """Make a rename in ``directory`` durable (best effort: not every platform opens folders)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


#: the mode a new file gets from open(): 0666 less the process's umask (read once, at import)
_FILE_MODE = 0o666 & ~_umask()


@contextlib.contextmanager
def atomic_path(path: StrPath) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` (same suffix); on a clean exit it replaces ``path``.

    The writer inside the block writes the whole file to the yielded path; on an exception the
    temporary file is removed and ``path`` is left as it was.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp" + target.suffix, dir=target.parent)
    try:  # mkstemp makes the file private (0600); the result gets the mode open() would give it
        os.fchmod(fd, _FILE_MODE)
    except (OSError, AttributeError):  # no fchmod (Windows) or a file system without modes
        pass
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        _fsync_file(tmp)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(target.parent)


def write_bytes(path: StrPath, data: bytes) -> None:
    """``data`` as the whole content of ``path``, atomically."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


def write_text(path: StrPath, text: str) -> None:
    """``text`` (UTF-8) as the whole content of ``path``, atomically."""
    write_bytes(path, text.encode("utf-8"))


def write_json(path: StrPath, value: Any, *, indent: int | None = 1, allow_nan: bool = False) -> None:
    """``value`` as JSON (no NaN by default), atomically."""
    write_text(path, json.dumps(value, indent=indent, allow_nan=allow_nan) + "\n")


def write_npz(path: StrPath, compressed: bool = True, **arrays: Any) -> None:
    """``arrays`` as one ``.npz`` at exactly ``path`` (numpy would append ``.npz`` to a bare name), atomically."""
    buffer = io.BytesIO()
    (np.savez_compressed if compressed else np.savez)(buffer, **arrays)
    write_bytes(path, buffer.getvalue())


def save_figure(fig: Any, path: StrPath, **kwargs: Any) -> None:
    """A matplotlib figure, ``fig.savefig(path, **kwargs)``, atomically (the format from ``path``'s suffix)."""
    kwargs.setdefault("format", Path(path).suffix.lstrip(".") or None)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **kwargs)


def save_model(model: Any, path: StrPath) -> None:
    """A Stable-Baselines3 model's ``save`` to exactly ``path`` (SB3 appends ``.zip`` to a bare name), atomically."""
    buffer = io.BytesIO()
    model.save(buffer)
    write_bytes(path, buffer.getvalue())


def inside(directory: StrPath, name: StrPath, what: str) -> Path:
    """``directory / name``, refusing a ``name`` that leaves ``directory``.

    Raises:
        ValueError: ``name`` is empty, absolute, or resolves (following ``..`` and symlinks) outside
            ``directory``; the message names ``what`` (e.g. ``--report-name``).
    """
    text = os.fspath(name)
    if not text or not text.strip():
        raise ValueError(f"{what}: expected a file name inside {os.fspath(directory)!r}, got {text!r}")
    if os.path.isabs(text):
        raise ValueError(f"{what}: expected a name inside {os.fspath(directory)!r}, got the absolute path {text!r}")
    base = Path(directory).resolve()
    target = (base / text).resolve()
    if target == base or base not in target.parents:
        raise ValueError(
            f"{what}: {text!r} leaves the output directory {os.fspath(directory)!r}; expected a name inside it"
        )
    return Path(directory) / text


#: The lock file of a folder `owned` by one process.
LOCK_NAME = ".selfdisc.lock"
#: The names `atomic_path` gives its temporary files: ``.<target>.<8 random characters>.tmp<suffix>``.
_TEMPORARY = re.compile(r"\..+\.[a-z0-9_]{8}\.tmp(\.[^./]*)?")


@contextlib.contextmanager
def owned(directory: StrPath, what: str) -> Iterator[Path]:
    """Hold ``directory`` (made if missing) for this process while the block runs; yields its path.

    The lock is the kernel's (``flock``) on ``directory/.selfdisc.lock``, which holds the owner's pid:
    it ends with the process however the process ends, so a lock file left by a killed process is
    simply taken over. Where the platform has no ``flock`` the folder is not locked.

    Raises:
        ValueError: another process holds ``directory``; the message names ``what`` (the option) and
            that process's pid.
    """
    folder = Path(directory)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # no flock (Windows): nothing to hold
        yield folder
        return
    try:
        fd = os.open(folder / LOCK_NAME, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o644)
    except OSError as error:
        raise ValueError(f"{what}: cannot lock {os.fspath(directory)!r} ({error.strerror or error})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.read(fd, 32).decode("ascii", "replace").strip() or "unknown"
            raise ValueError(
                f"{what}: {os.fspath(directory)!r} is in use by another process (pid {holder}); "
                f"wait for it to end or choose another {what}"
            ) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield folder
    finally:
        os.close(fd)  # the lock ends with the file's last descriptor; the file stays (removing it would race)


def remove_stale(directory: StrPath) -> list[str]:
    """Remove the temporary files of interrupted `atomic_path` writes in ``directory`` (not below it);
    returns their names. Only regular files of that name pattern are removed, never a symlink."""
    removed: list[str] = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        if _TEMPORARY.fullmatch(entry.name) and stat.S_ISREG(entry.stat(follow_symlinks=False).st_mode):
            with contextlib.suppress(OSError):
                os.unlink(entry.path)
                removed.append(entry.name)
    return sorted(removed)
