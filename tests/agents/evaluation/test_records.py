"""``--resume`` reads only whole, valid run records; a broken record or frames file is warned about and re-run.

The broken contents are built by ``scripts/hostile_inputs.py`` (what a crash, a stray edit or a full disk
leaves); the record and frames they break come from a real short evaluation.
"""

from __future__ import annotations

import importlib.util
import json
import shutil
import warnings
import zipfile
from pathlib import Path
from typing import Any

import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.evaluation.records import RESUME_KEYS, RecordWarning, frames_path, load_record

_SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "hostile_inputs.py"
STEPS = 30


def _module() -> Any:
    spec = importlib.util.spec_from_file_location("hostile_inputs", _SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


hostile = _module()


def _eval(out: Path, *extra: str) -> int:
    args = ["eval", "--out", str(out), "--scenes", "paper-1", "--seeds", "0,1", "--steps", str(STEPS)]
    return cli.main([*args, "--no-illusion", *extra])


@pytest.fixture(scope="module")
def saved(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("records")
    assert _eval(out) == 0
    return out


def _expect(rec: dict[str, Any]) -> dict[str, Any]:
    return {k: rec[k] for k in RESUME_KEYS}


def test_whole_record_loads(saved: Path) -> None:
    path = saved / "runs" / "paper-1__s0__naive.json"
    rec = json.loads(path.read_text())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        loaded = load_record(str(path), _expect(rec), need_frames=True)
    assert loaded == rec and rec["frames_saved"] >= 1
    other = {**_expect(rec), "steps_requested": STEPS + 1}  # another run's settings: named, not reused
    with pytest.warns(
        RecordWarning, match=rf"{path.name}: made with steps_requested = {STEPS}, this evaluation has {STEPS + 1}"
    ):
        assert load_record(str(path), other, need_frames=True) is None


def test_resume_keys_a_saved_run_to_the_model_file_that_made_it(saved: Path, tmp_path: Path) -> None:
    from selfdisc_gym.agents.evaluation.evaluate import policy_digest

    model = tmp_path / "model.zip"
    model.write_bytes(b"first model")
    rec = json.loads((saved / "runs" / "paper-1__s1__naive.json").read_text())
    rec |= {"policy_spec": str(model), "policy_digest": policy_digest(str(model))}
    run = tmp_path / "run.json"
    run.write_text(json.dumps(rec))
    assert load_record(str(run), _expect(rec), False) == rec
    model.write_bytes(b"another model, same path")
    with pytest.warns(RecordWarning, match="made with policy_digest = "):
        assert load_record(str(run), {**_expect(rec), "policy_digest": policy_digest(str(model))}, False) is None
    assert policy_digest("naive") is None


def test_broken_records_warn_and_are_not_used(saved: Path, tmp_path: Path) -> None:
    good = saved / "runs" / "paper-1__s0__naive.json"
    rec = json.loads(good.read_text())
    for name, (content, _what) in hostile.broken_records(_expect(rec)).items():
        path = tmp_path / f"{name}.json"
        path.write_bytes(content)
        with pytest.warns(RecordWarning, match=rf"{path.name}: .*running it again"):
            assert load_record(str(path), _expect(rec), need_frames=False) is None, name
    npz = saved / "runs" / "paper-1__s0__naive.frames.npz"
    cases = {
        "truncated": lambda p: hostile.truncate(p),
        "garbage": lambda p: p.write_bytes(bytes(range(256)) * 8),
        "empty": lambda p: p.write_bytes(b""),
        "missing-array": lambda p: _drop_member(p, "table.npy"),
        "absent": lambda p: p.unlink(),
    }
    for name, brk in cases.items():
        path = tmp_path / f"{name}.json"
        shutil.copy(good, path)
        shutil.copy(npz, frames_path(str(path)))
        brk(Path(frames_path(str(path))))
        with pytest.warns(RecordWarning, match=rf"{name}.frames.npz: "):
            assert load_record(str(path), _expect(rec), need_frames=True) is None, name


def _drop_member(path: Path, member: str) -> None:
    with zipfile.ZipFile(path) as z:
        kept = {n: z.read(n) for n in z.namelist() if n != member}
    with zipfile.ZipFile(path, "w") as z:
        for n, raw in kept.items():
            z.writestr(n, raw)


@pytest.mark.slow
def test_resume_reruns_what_is_broken(saved: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    shutil.copytree(saved, out)
    runs = out / "runs"
    first, second = runs / "paper-1__s0__naive.json", runs / "paper-1__s1__naive.json"
    hostile.truncate(Path(frames_path(str(first))))  # frames cut short beside a valid JSON
    keys = {k: json.loads(second.read_text())[k] for k in RESUME_KEYS}
    second.write_text(json.dumps(keys))  # the resume keys, no content
    with pytest.warns(RecordWarning) as caught:
        assert _eval(out, "--resume") == 0
    named = sorted(str(w.message).split(": ")[1] for w in caught if w.category is RecordWarning)
    assert named == [str(first)[:-5] + ".frames.npz", str(second)]
    results = json.loads((out / "results.json").read_text())
    assert results["settings"]["resumed_runs"] == 0
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecordWarning)
        assert _eval(out, "--resume") == 0
    assert json.loads((out / "results.json").read_text())["settings"]["resumed_runs"] == 2


def test_made_up_numbers_are_named_and_not_used(saved: Path, tmp_path: Path) -> None:
    """Well-formed JSON whose counts the run could not have made: "discovered 999 of 1", -5 false, ..."""
    rec = json.loads((saved / "runs" / "paper-1__s0__naive.json").read_text())
    for name, (content, what) in hostile.made_up_records(rec).items():
        path = tmp_path / f"{name}.json"
        path.write_bytes(content)
        with pytest.warns(RecordWarning, match=rf"{path.name}: .*running it again"):
            assert load_record(str(path), _expect(rec), need_frames=False) is None, what


def test_only_regular_files_are_read(saved: Path, tmp_path: Path) -> None:
    """A FIFO, /dev/zero, a folder, a 1 GB file: refused at once, by name, nothing read."""
    rec = json.loads((saved / "runs" / "paper-1__s0__naive.json").read_text())
    for name, (path, _what) in hostile.special_files(tmp_path).items():
        with pytest.warns(RecordWarning, match=rf"{path.name}: not a readable JSON record"):
            assert load_record(str(path), _expect(rec), need_frames=False) is None, name


def test_frames_are_read_within_their_declared_sizes(
    saved: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from selfdisc_gym.agents.evaluation import episode

    monkeypatch.setattr(episode, "MAX_FRAMES_BYTES", 2 << 20)  # the bomb inflates past it: 3 MB, not 300
    good = saved / "runs" / "paper-1__s0__naive.json"
    rec = json.loads(good.read_text())
    for name, (content, what) in hostile.broken_frames(Path(frames_path(str(good))), 3 << 20).items():
        path = tmp_path / f"{name}.json"
        shutil.copy(good, path)
        Path(frames_path(str(path))).write_bytes(content)
        with pytest.warns(RecordWarning, match=rf"{name}.frames.npz: "):
            assert load_record(str(path), _expect(rec), need_frames=True) is None, what


def test_a_second_evaluation_into_one_out_is_refused_with_the_first_ones_pid(tmp_path: Path) -> None:
    import os

    from selfdisc_gym.agents import storage

    with storage.owned(tmp_path, "--out"):
        with pytest.raises(ValueError, match=rf"--out: .* is in use by another process \(pid {os.getpid()}\)"):
            _eval(tmp_path)
    assert not (tmp_path / "runs").exists()  # refused before any run
    with storage.owned(tmp_path, "--out"):  # released at the end: the next one may take it
        pass


def test_stale_temporaries_of_a_killed_write_are_removed(saved: Path, tmp_path: Path) -> None:
    from selfdisc_gym.agents.evaluation.evaluate import EvalSettings, evaluate

    out = tmp_path / "out"
    shutil.copytree(saved, out)
    stale = [out / ".results.json.k1ll3d_x.tmp.json", out / "runs" / ".paper-1__s0__naive.frames.npz.abcd1234.tmp.npz"]
    for path in stale:
        path.write_bytes(b"half a write")
    kept = out / "runs" / ".notes.tmp"  # not a name a write gives its temporary: left alone
    kept.write_bytes(b"mine")
    settings = EvalSettings(out=str(out), scenes="paper-1", seeds="0,1", steps=STEPS, resume=True, no_illusion=True)
    assert evaluate(settings) == 0
    assert not any(p.exists() for p in stale) and kept.exists()


def test_the_hostile_inputs_harness_finds_nothing_on_a_fast_subset(saved: Path, tmp_path: Path) -> None:
    """``scripts/hostile_inputs.py``'s cases of the records and friends, 3 random variations each (those of
    model files and checkpoints are ``policies/test_model_file.py``'s and ``training/test_resume.py``'s):
    each refused by name or taken whole."""
    kinds = ("run record", "frames file", "scene file", "notes", "wrapper image")
    cases = hostile.build_cases(tmp_path, saved, 3, 0, 1 << 20, kinds)
    assert {c.kind for c in cases} == set(kinds)
    outcomes = {(c.kind, c.name): hostile.try_case(c) for c in cases}
    bad = {k: v for k, v in outcomes.items() if v[0] not in ("refused", "accepted")}
    assert not bad
