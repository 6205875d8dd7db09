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
    other = {**_expect(rec), "steps_requested": STEPS + 1}  # another run: no warning, not reused
    with warnings.catch_warnings():
        warnings.simplefilter("error")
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
