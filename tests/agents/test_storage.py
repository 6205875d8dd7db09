"""Atomic writes (``agents/storage.py``): an interrupted or failing write leaves the old file whole and no
temporary file; names are kept inside their folder; no writer in the package bypasses the module."""

from __future__ import annotations

import errno
import os
import re
import stat
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pytest
from selfdisc_gym.agents import storage

matplotlib.use("Agg")
AGENTS = Path(storage.__file__).resolve().parent


def _fail_fsync(_fd: int) -> None:
    raise OSError(errno.ENOSPC, "No space left on device")


def test_writes_replace_whole_files(tmp_path: Path) -> None:
    storage.write_json(tmp_path / "a.json", {"x": [1, 2]})
    assert (tmp_path / "a.json").read_text() == '{\n "x": [\n  1,\n  2\n ]\n}\n'
    storage.write_npz(tmp_path / "f.frames.npz", step=np.arange(3))
    with np.load(tmp_path / "f.frames.npz") as z:
        assert z["step"].tolist() == [0, 1, 2]
    import matplotlib.pyplot as plt

    fig = plt.figure()
    storage.save_figure(fig, tmp_path / "fig.png", dpi=20)
    plt.close(fig)
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "f.frames.npz", "fig.png"]
    with pytest.raises(ValueError, match="not JSON compliant"):
        storage.write_json(tmp_path / "a.json", {"x": float("nan")})
    assert "nan" not in (tmp_path / "a.json").read_text().lower()


def test_a_failed_write_keeps_the_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "results.json"
    storage.write_text(target, "old, whole\n")
    monkeypatch.setattr(storage.os, "fsync", _fail_fsync)  # a full disk at the flush
    with pytest.raises(OSError, match="No space"):
        storage.write_text(target, "new" * 1000)
    monkeypatch.undo()
    with pytest.raises(KeyboardInterrupt), storage.atomic_path(target) as tmp:
        tmp.write_text("half")
        raise KeyboardInterrupt  # Ctrl-C in the middle of a write
    assert target.read_text() == "old, whole\n"
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_save_model_writes_exactly_the_path(tmp_path: Path) -> None:
    class Model:
        def save(self, f: Any) -> None:
            f.write(b"PK model")

    storage.save_model(Model(), tmp_path / "ckpt")  # SB3 itself would append .zip
    assert (tmp_path / "ckpt").read_bytes() == b"PK model"


def test_inside(tmp_path: Path) -> None:
    assert storage.inside(tmp_path, "results.md", "--report-name") == tmp_path / "results.md"
    assert storage.inside(tmp_path, "sub/r.md", "--report-name") == tmp_path / "sub" / "r.md"
    (tmp_path / "link").symlink_to(tmp_path.parent)
    for bad in ("../x.md", "/etc/x.md", "", "sub/../../x.md", "link/x.md", "."):
        with pytest.raises(ValueError, match="--report-name"):
            storage.inside(tmp_path, bad, "--report-name")


#: Writers that truncate a file in place; only agents/storage.py may call them.
_IN_PLACE = re.compile(
    r"open\([^)]*['\"][wa]b?['\"]|\.write_text\(|\.write_bytes\(|\.savefig\(|np\.savez|\.save\(|json\.dump\("
)

#: Calls that look like in-place writes but go through agents/storage.py.
_ATOMIC = ("storage.", "model.save(buffer)", "report.write_text(", "snapshots.save(")


def test_no_writer_bypasses_storage() -> None:
    offenders = []
    for path in sorted(AGENTS.rglob("*.py")):
        if path.name == "storage.py" or path.parent.name == "__pycache__":
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("#")[0]
            if _IN_PLACE.search(code) and not any(ok in code for ok in _ATOMIC):
                offenders.append(f"{path.relative_to(AGENTS)}:{n}: {line.strip()}")
    # the demo video is written by imageio/OpenCV streaming writers (pictures/video.py): not a result file
    assert offenders == [], "\n".join(offenders)


@pytest.mark.skipif(os.name != "posix", reason="file modes")
def test_written_files_get_the_mode_open_gives_not_mkstemps_private_one(tmp_path: Path) -> None:
    plain = tmp_path / "plain.txt"
    plain.write_text("x")  # what open() gives under this process's umask (0644 under the usual 022)
    storage.write_text(tmp_path / "atomic.txt", "x")
    mode = stat.S_IMODE((tmp_path / "atomic.txt").stat().st_mode)
    assert mode == stat.S_IMODE(plain.stat().st_mode)
