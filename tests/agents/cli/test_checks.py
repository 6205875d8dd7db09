"""Every option and scene name is checked before the first run; a worker's error shows its own cause;
Ctrl-C ends in one line with exit code 130 and keeps the finished runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.evaluation.records import RESUME_KEYS, load_record
from selfdisc_gym.agents.training.envs import SelfDiscoverFactory, make_vec_env
from selfdisc_gym.agents.training.workers import WorkerValueError


def _eval(out: Path, *extra: str) -> int:
    return cli.main(["eval", "--out", str(out), "--seeds", "1", "--steps", "5", "--no-illusion", *extra])


def test_eval_refuses_bad_values_before_the_first_run(tmp_path: Path) -> None:
    cases = {
        ("--scenes", "paper-1,paper-99"): r"--scenes: unknown scene 'paper-99'; known scenes: paper-1, .*illusion",
        ("--scenes", "paper-1", "--report-name", "../x.md"): r"--report-name: '\.\./x\.md' leaves the output",
        ("--scenes", "paper-1", "--report-name", "/tmp/x.md"): r"--report-name: .*absolute path",
        ("--scenes", "paper-1", "--seeds", "1000000000"): r"--seeds: expected a count of seeds between 1 and 1000",
        ("--scenes", "paper-1", "--seeds", "5,3000000000"): r"--seeds: expected seeds between 0 and 2147483647",
        ("--scenes", "paper-1", "--steps", "10000000"): r"--steps: expected an integer between 1 and 100000",
    }
    for extra, message in cases.items():
        started = time.perf_counter()
        with pytest.raises(ValueError, match=message):
            _eval(tmp_path, *extra)
        assert time.perf_counter() - started < 5.0, extra
        assert not list((tmp_path / "runs").glob("*.json")) if (tmp_path / "runs").exists() else True
    assert not (tmp_path.parent / "x.md").exists()


def test_eval_one_line_error_and_exit_code(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["eval", "--out", str(tmp_path), "--scenes", "nope"], handle_errors=True) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("selfdisc eval: error: --scenes: unknown scene 'nope'")


def test_train_refuses_an_unknown_scene_at_once(tmp_path: Path) -> None:
    for option in ("--scenes", "--eval-scenes"):
        started = time.perf_counter()
        args = ["train", "--out", str(tmp_path / option), option, "paper-2,atlantis", "--no-progress"]
        with pytest.raises(ValueError, match=rf"{option}: unknown scene 'atlantis'; known scenes: paper-1"):
            cli.main(args)
        assert time.perf_counter() - started < 5.0
        assert not (tmp_path / option / "model.zip").exists()
    with pytest.raises(ValueError, match="--n-envs: expected an integer between 1 and 64"):
        cli.main(["train", "--out", str(tmp_path / "n"), "--n-envs", "0"])


@pytest.mark.slow
def test_a_worker_error_surfaces_with_its_own_cause() -> None:
    with pytest.raises(WorkerValueError, match=r"training worker\d failed: ValueError: unknown scene 'atlantis'"):
        make_vec_env(SelfDiscoverFactory(("atlantis",), 50), 2)
    # a scene drawn at a reset inside a running worker (SceneSampler), not at build time
    venv = make_vec_env(SelfDiscoverFactory(("paper-1", "atlantis"), 50), 2)
    try:
        venv.seed(0)
        with pytest.raises(WorkerValueError, match=r"ValueError: unknown scene 'atlantis'.* \(at .*reset"):
            for _ in range(10):
                venv.reset()
    finally:
        venv.close()


@pytest.mark.slow
def test_ctrl_c_ends_in_one_line_and_keeps_finished_runs(tmp_path: Path) -> None:
    cmd = [sys.executable, "-m", "selfdisc_gym", "eval", "--out", str(tmp_path), "--scenes", "paper-1,paper-2"]
    cmd += ["--seeds", "1", "--steps", "400", "--no-illusion"]
    # as from a terminal: a shell without job control starts background jobs with SIGINT ignored, which
    # a child inherits and Python then never turns into KeyboardInterrupt
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ),
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    first = tmp_path / "runs" / "paper-1__s0__naive.json"
    deadline = time.monotonic() + 240
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("selfdisc eval: interrupted (Ctrl-C); the runs that finished are kept in")
    rec = json.loads(first.read_text())
    assert load_record(str(first), {k: rec[k] for k in RESUME_KEYS}, need_frames=True) == rec
    assert not (tmp_path / "runs" / "paper-2__s0__naive.json").exists()


def test_train_names_an_unknown_hyperparameter_and_lists_the_valid_ones(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"--hp: 'bogus_key' is not a hyperparameter of PPO; valid: .*learning_rate"):
        cli.main(["train", "--out", str(tmp_path), "--hp", "bogus_key=1", "--no-progress"])
    assert not (tmp_path / "model.zip").exists()
