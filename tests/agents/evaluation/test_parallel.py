"""`selfdisc eval --ray` (agents/evaluation/parallel.py): the same records as the serial run, resumable.

A local Ray cluster of two CPUs runs the same few short runs that the serial evaluation runs in this
process; every record (but its wall-clock ``timing``), every kept frame and the aggregated results must
be identical.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.evaluation import parallel

ray = pytest.importorskip("ray", reason="the [ray] extra")

ARGS = ["--scenes", "paper-1,paper-8", "--seeds", "1", "--steps", "45", "--policy", "naive,random-reach"]
KEYS = ["paper-1__s0__naive", "paper-8__s0__naive", "paper-1__s0__random-reach", "paper-8__s0__random-reach"]
KEYS += ["illusion__s0__naive"]


@pytest.fixture(scope="module")
def cluster() -> Iterator[None]:
    started = parallel.connect(num_cpus=2)
    assert ray.cluster_resources().get("CPU") == 2.0
    yield
    if started:
        ray.shutdown()


def _record(out: Path, key: str) -> dict[str, Any]:
    rec = json.loads((out / "runs" / f"{key}.json").read_text())
    assert set(rec["timing"]) >= {"wall_s", "steps_per_s"}
    del rec["timing"]  # wall-clock: the only part of a record that differs between two runs
    return rec


def _results(out: Path) -> dict[str, Any]:
    res = json.loads((out / "results.json").read_text())
    for key in ("timings", "settings"):
        res.pop(key)
    return res


@pytest.fixture(scope="module")
def serial_and_ray(cluster: None, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    serial, distributed = tmp_path_factory.mktemp("serial"), tmp_path_factory.mktemp("ray")
    assert cli.main(["eval", "--out", str(serial), *ARGS]) == 0
    assert cli.main(["eval", "--out", str(distributed), *ARGS, "--ray", "--ray-workers", "2"]) == 0
    return serial, distributed


def test_ray_evaluation_writes_the_serial_records(serial_and_ray: tuple[Path, Path]) -> None:
    serial, distributed = serial_and_ray
    assert sorted(p.stem for p in (distributed / "runs").glob("*.json")) == sorted(KEYS)
    for key in KEYS:
        a, b = _record(serial, key), _record(distributed, key)
        assert a == b, key
        assert a["n_steps"] == 45 and a["key"] == key
    assert _record(serial, KEYS[0]) != _record(serial, KEYS[1])  # the runs differ from one another
    frames = [k for k in KEYS if (serial / "runs" / f"{k}.frames.npz").exists()]
    assert frames == ["paper-1__s0__naive", "paper-8__s0__naive", "illusion__s0__naive"]
    for key in frames:
        with (
            np.load(serial / "runs" / f"{key}.frames.npz") as x,
            np.load(distributed / "runs" / f"{key}.frames.npz") as y,
        ):
            assert sorted(x.files) == sorted(y.files)
            for name in x.files:
                np.testing.assert_array_equal(x[name], y[name], err_msg=f"{key}: {name}")
    assert _results(serial) == _results(distributed)


def test_ray_evaluation_resumes_from_the_saved_records(serial_and_ray: tuple[Path, Path]) -> None:
    serial, distributed = serial_and_ray
    kept = distributed / "runs" / f"{KEYS[0]}.json"
    before = kept.read_bytes()
    (distributed / "runs" / f"{KEYS[2]}.json").unlink()
    assert cli.main(["eval", "--out", str(distributed), *ARGS, "--ray", "--resume"]) == 0
    settings = json.loads((distributed / "results.json").read_text())["settings"]
    assert settings["resumed_runs"] == len(KEYS) - 1
    assert kept.read_bytes() == before  # not run again
    assert _record(distributed, KEYS[2]) == _record(serial, KEYS[2])  # run again, the same


def test_connect_joins_the_cluster_ray_address_names(monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", lambda **kw: calls.append(kw))
    monkeypatch.setenv("RAY_ADDRESS", "ray://head.example:10001")
    assert parallel.connect(num_cpus=2) is True
    monkeypatch.delenv("RAY_ADDRESS")
    assert parallel.connect() is True
    assert calls[0]["address"] == "ray://head.example:10001" and "num_cpus" not in calls[0]
    assert calls[1]["address"] is None and calls[1]["num_cpus"] is None  # a local cluster on every core


def test_bad_worker_count_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="--ray-workers: expected 0 .* got -1"):
        cli.main(["eval", "--out", str(tmp_path), *ARGS, "--ray", "--ray-workers", "-1"])


def test_ray_evaluation_of_a_scene_file_keeps_its_specs(cluster: None, tmp_path: Path) -> None:
    spec = {"shape": "box", "size": [0.03, 0.03, 0.03], "rgba": [1, 0, 0, 1], "xy": [0.0, 0.05], "kind": "movable"}
    scenes = tmp_path / "mine.json"
    scenes.write_text(json.dumps({"one-cube": [spec]}))
    args = ["--scenes", str(scenes), "--seeds", "1", "--steps", "30", "--no-illusion"]
    assert cli.main(["eval", "--out", str(tmp_path / "serial"), *args]) == 0
    assert cli.main(["eval", "--out", str(tmp_path / "ray"), *args, "--ray"]) == 0
    (path,) = (tmp_path / "ray" / "runs").glob("*.json")
    a, b = _record(tmp_path / "serial", path.stem), _record(tmp_path / "ray", path.stem)
    assert a == b and b["scene_file"] == str(scenes) and len(b["objects"]) == 1
    (kept,) = b["scene_specs"]  # the file's spec, canonicalised (defaults filled in)
    assert {k: kept[k] for k in spec} == {**spec, "rgba": [1.0, 0.0, 0.0, 1.0]}
