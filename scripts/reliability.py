"""Try every hostile or broken input of docs/RELIABILITY.md and write the table from what happens now.

    python scripts/reliability.py [--out docs/RELIABILITY.md] [--quick]

Each case is run for real, here and now (a hostile model zip, a broken run record, a bad option, a
Ctrl-C, 2000 resets of paper-9, a 6000-step episode, ...); its row says what was tried, what happened
(the error's first line, the exit code, the number measured; TMP stands for the script's temporary
folder) and whether that is what the project promises. The exit code is 1 if any case is not. ``--quick`` shortens the two long measurements (for a
smoke run; the document is then marked as such). The cases of the environment and the wrapper are in
``scripts/reliability_env.py``; the hostile inputs are built by ``scripts/hostile_inputs.py``.
"""

from __future__ import annotations

import argparse
import contextlib
import errno
import functools
import io
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import hostile_inputs as hostile  # noqa: E402
import reliability_env  # noqa: E402
from reliability_env import first_line  # noqa: E402

#: (area, what was tried, the case: () -> (what happens now, as promised))
Case = tuple[str, str, Callable[[], tuple[str, bool]]]


def _cli(args: list[str]) -> tuple[int, str]:
    from selfdisc_gym.agents import cli

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(args, handle_errors=True)
    lines = [
        ln for ln in err.getvalue().splitlines() if ln.startswith("selfdisc ") and ("error:" in ln or "Ctrl-C" in ln)
    ]
    return code, (lines[-1] if lines else "")[:220]


def model_cases(work: Path) -> list[Case]:
    from selfdisc_gym.agents.evaluation.evaluate import make_env
    from selfdisc_gym.agents.policies import shipped_model
    from selfdisc_gym.agents.policies.learned import load_policy

    shipped = Path(shipped_model("ppo-reach"))
    marker = work / "payload-ran"
    extra = hostile.model_with_extra_entry(shipped, work / "extra.zip", marker)
    hidden = hostile.model_with_hidden_payload(shipped, work / "hidden.zip", marker)
    env = make_env(20)

    def load(path: Path) -> tuple[str, bool]:
        try:
            policy = load_policy(path, env)
            obs, _ = env.reset(seed=0, options={"scene": "paper-1"})
            what = f"loads and acts (action shape {policy(obs).shape})"
            ok = True
        except ValueError as error:
            what, ok = f"refused: {first_line(error)}", path == extra
        ran = marker.exists()
        return f"{what}; payload ran: {'YES' if ran else 'no'}", ok and not ran

    def command(args: list[str]) -> tuple[str, bool]:
        code, line = _cli(args)
        ran = marker.exists()
        return f"exit {code}; {line or 'finished normally'}; payload ran: {'YES' if ran else 'no'}", not ran

    short = ["--scenes", "paper-1", "--seeds", "1", "--steps", "5", "--no-illusion"]
    return [
        ("model", "`load_policy` on the shipped model with a pickled payload added to `data`", lambda: load(extra)),
        ("model", "`load_policy` on the shipped model with a payload inside `observation_space`", lambda: load(hidden)),
        (
            "model",
            "`selfdisc eval --policy` the first file",
            lambda: command(["eval", "--out", str(work / "e1"), *short, "--policy", str(extra)]),
        ),
        (
            "model",
            "`selfdisc eval --policy` the second file",
            lambda: command(["eval", "--out", str(work / "e2"), *short, "--policy", str(hidden)]),
        ),
        (
            "model",
            "`selfdisc demo --policy` the second file",
            lambda: command(["demo", "--out", str(work / "d"), "--steps", "5", "--policy", str(hidden)]),
        ),
    ]


def resume_cases(work: Path) -> list[Case]:
    from selfdisc_gym.agents.evaluation.records import RESUME_KEYS, RecordWarning, frames_path, load_record

    out = work / "resume"
    _cli(["eval", "--out", str(out), "--scenes", "paper-1", "--seeds", "1", "--steps", "30", "--no-illusion"])
    good = out / "runs" / "paper-1__s0__naive.json"
    rec = json.loads(good.read_text())
    expect = {k: rec[k] for k in RESUME_KEYS}

    def attempt(path: Path, frames: bool) -> tuple[str, bool]:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            loaded = load_record(str(path), expect, frames)
        named = [str(w.message) for w in caught if w.category is RecordWarning]
        if loaded is not None:
            return "used as a finished run", False
        return f"warned ({named[0] if named else 'no warning'}); run again", bool(named) and path.stem in named[0]

    cases: list[Case] = []
    for name, (content, what) in hostile.broken_records(expect).items():
        path = work / f"{name}.json"
        path.write_bytes(content)
        cases.append(
            ("resume", f"`--resume` over a run record holding {what}", functools.partial(attempt, path, False))
        )
    cut = work / "cut.json"
    cut.write_bytes(good.read_bytes())
    Path(frames_path(str(cut))).write_bytes(Path(frames_path(str(good))).read_bytes())
    hostile.truncate(Path(frames_path(str(cut))))
    cases.append(
        ("resume", "`--resume` over a truncated `.frames.npz` beside a valid JSON", lambda: attempt(cut, True))
    )
    return cases


def write_cases(work: Path) -> list[Case]:
    from selfdisc_gym.agents import storage

    target = work / "results.json"

    def full_disk() -> tuple[str, bool]:
        storage.write_json(target, {"old": True})
        real = os.fsync

        def no_space(_fd: Any) -> None:
            raise OSError(errno.ENOSPC, "No space left on device")

        os.fsync = no_space  # type: ignore[assignment]  # a full disk, simulated
        try:
            storage.write_json(target, {"new": list(range(1000))})
        except OSError as error:
            what = f"{first_line(error)}; the old file is whole: {json.loads(target.read_text()) == {'old': True}}"
        finally:
            os.fsync = real
        left = sorted(p.name for p in work.glob(".results.json*"))
        return f"{what}; temporary files left: {left or 'none'}", "True" in what and not left

    def grep() -> tuple[str, bool]:
        code = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/agents/test_storage.py"],
            cwd=HERE.parent,
            capture_output=True,
            text=True,
        )
        last = code.stdout.strip().splitlines()[-1] if code.stdout.strip() else code.stderr[-200:]
        return f"tests/agents/test_storage.py (no in-place writer in agents/): {last}", code.returncode == 0

    return [
        ("writes", "a full disk while results.json is replaced", full_disk),
        ("writes", "results.json, results.md, figures, .frames.npz, checkpoints, model.zip, train.json", grep),
    ]


def cli_cases(work: Path) -> list[Case]:
    def timed(args: list[str], expect: str) -> Callable[[], tuple[str, bool]]:
        def run() -> tuple[str, bool]:
            t0 = time.perf_counter()
            code, line = _cli(args)
            wall = time.perf_counter() - t0
            return f"exit {code} after {wall:.1f} s: {line}", code == 2 and expect in line and wall < 10

        return run

    ev = ["eval", "--out", str(work / "cli"), "--steps", "5", "--no-illusion"]
    tr = ["train", "--out", str(work / "train"), "--no-progress"]
    return [
        (
            "cli",
            "`selfdisc eval --scenes paper-1,paper-99`",
            timed([*ev, "--scenes", "paper-1,paper-99"], "known scenes"),
        ),
        (
            "cli",
            "`selfdisc train --eval-scenes paper-6,atlantis`",
            timed([*tr, "--eval-scenes", "paper-6,atlantis"], "known scenes"),
        ),
        (
            "cli",
            "`selfdisc train --scenes random,atlantis`",
            timed([*tr, "--scenes", "random,atlantis"], "known scenes"),
        ),
        (
            "cli",
            "`selfdisc eval --report-name ../x.md`",
            timed([*ev, "--scenes", "paper-1", "--report-name", "../x.md"], "leaves"),
        ),
        (
            "cli",
            "`selfdisc eval --seeds 1000000000`",
            timed([*ev, "--scenes", "paper-1", "--seeds", "1000000000"], "between 1 and 1000"),
        ),
        ("cli", "a bad scene drawn inside a SubprocVecEnv worker", worker_case),
        ("cli", "Ctrl-C during `selfdisc eval` (after its first run)", lambda: ctrl_c(work / "ctrl-c")),
        (
            "train",
            "`selfdisc train --resume-from` a checkpoint of 64 steps, `--timesteps 96`",
            lambda: resume_from(work),
        ),
    ]


def worker_case() -> tuple[str, bool]:
    from selfdisc_gym.agents.training.envs import SelfDiscoverFactory, make_vec_env

    venv = make_vec_env(SelfDiscoverFactory(("paper-1", "atlantis"), 30), 2)
    try:
        venv.seed(0)
        for _ in range(10):
            venv.reset()
    except Exception as error:
        return f"{first_line(error)}"[:220], "unknown scene 'atlantis'" in str(error)
    finally:
        venv.close()
    return "no error", False


def ctrl_c(out: Path) -> tuple[str, bool]:
    from selfdisc_gym.agents.evaluation.records import RESUME_KEYS, load_record

    cmd = [sys.executable, "-m", "selfdisc_gym", "eval", "--out", str(out), "--scenes", "paper-1,paper-2"]
    proc = subprocess.Popen(
        [*cmd, "--seeds", "1", "--steps", "400", "--no-illusion"],
        stderr=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        text=True,
    )
    first = out / "runs" / "paper-1__s0__naive.json"
    deadline = time.monotonic() + 300
    while not first.exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    last = err.strip().splitlines()[-1] if err.strip() else ""
    rec = json.loads(first.read_text()) if first.exists() else {}
    kept = bool(rec) and load_record(str(first), {k: rec.get(k) for k in RESUME_KEYS}, True) == rec
    ok = proc.returncode == 130 and "Traceback" not in err and kept
    return f"exit {proc.returncode}; `{last[:150]}`; first run kept and valid: {kept}", ok


def resume_from(work: Path) -> tuple[str, bool]:
    base = ["train", "--action", "joint", "--n-envs", "1", "--episode-steps", "32", "--eval-scenes", "paper-6"]
    base += ["--eval-steps", "10", "--eval-freq", "0", "--checkpoint-freq", "64", "--no-progress"]
    base += ["--hp", "n_steps=32", "--hp", "batch_size=32", "--hp", "n_epochs=1"]
    _cli([*base, "--timesteps", "64", "--out", str(work / "t1")])
    code, line = _cli(
        [
            *base,
            "--timesteps",
            "96",
            "--out",
            str(work / "t2"),
            "--resume-from",
            str(work / "t1" / "checkpoints" / "ppo_64_steps.zip"),
        ]
    )
    summary = json.loads((work / "t2" / "train.json").read_text()) if code == 0 else {}
    done = summary.get("timesteps")
    return f"exit {code} {line}; train.json: timesteps {done}, resumed_from {summary.get('resumed_from')}", done == 96


def table(rows: list[tuple[str, str, str, bool]]) -> str:
    out = ["| area | what was tried | what happens now | as promised |", "|---|---|---|---|"]
    for area, tried, now, ok in rows:
        out.append(f"| {area} | {tried} | {now.replace('|', '/')} | {'yes' if ok else '**NO**'} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(HERE.parent / "docs" / "RELIABILITY.md"))
    parser.add_argument("--quick", action="store_true", help="short memory measurements (smoke run)")
    args = parser.parse_args(argv)
    rows: list[tuple[str, str, str, bool]] = []
    with tempfile.TemporaryDirectory(prefix="selfdisc-reliability-") as tmp:
        work = Path(tmp)
        groups = [model_cases, resume_cases, write_cases, cli_cases]
        cases = [c for g in groups for c in g(work)] + reliability_env.cases(quick=args.quick)
        for i, (area, tried, run) in enumerate(cases, 1):
            t0 = time.perf_counter()
            try:
                now, ok = run()
            except Exception as error:  # a case that crashes is reported, not hidden
                now, ok = f"the case itself failed: {first_line(error)}", False
            rows.append((area, tried, now.replace(tmp, "TMP"), ok))  # no path of this machine in the document
            print(f"[{i}/{len(cases)}] {'ok ' if ok else 'NO '} {tried} ({time.perf_counter() - t0:.1f} s)", flush=True)
    doc = Path(args.out).read_text() if Path(args.out).exists() else ""
    head = doc.split("<!-- table -->")[0] if "<!-- table -->" in doc else "# Reliability\n\n"
    quick = "\n\n(`--quick` run: the memory cases were shortened.)" if args.quick else ""
    from selfdisc_gym.agents.storage import write_text

    write_text(args.out, f"{head}<!-- table -->\n{table(rows)}{quick}\n")
    bad = [r for r in rows if not r[3]]
    print(f"wrote {args.out}: {len(rows) - len(bad)} of {len(rows)} cases as promised")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
