"""``selfdisc eval``: the paper's experiments (section V) in simulation, scored against ground truth.

Runs each policy (default: the naive motion) with the perception wrapper on every scene and seed, and
the illusion scene with the first policy when the paper scenes are run, with the environment's default
noise. The scenes (``plan.py``): the paper scenes, named scenes and ranges, scene files (``--scenes
my_scenes.json``) and whole suites (``--suite proc-test``, ``--suite proc-val --limit 20``), each
reported under its suite in results.json's "suites" section. Each finished run
(scene, seed, policy) is saved as ``OUT/runs/<scene>__s<seed>__<policy>.json`` as soon as it ends
(``--resume`` skips the ones already there, made by the same policy, steps and scene specs); the runs of
the first seed with the first policy on the main scenes (those of ``--scenes``, or of ``--suite`` alone)
also keep a few raw frames (``.frames.npz``) for the pictures. At the end: ``OUT/results.json`` (the schema
of docs/ARCHITECTURE.md plus spread, one-frame-per-second figures, per-policy comparison, timings),
``OUT/results.md`` (the Fig. 7 table beside the paper's) and ``OUT/figures/fig*.png``.

Example::

    selfdisc eval --out docs --seeds 3 --report-name RESULTS.md
    selfdisc eval --scenes paper-1,paper-4 --seeds 0,5 --policy naive,random --steps 300
    selfdisc eval --suite proc-val --limit 20 --policy oracle,random-reach --out val
    selfdisc eval --scenes my_scenes.json --seeds 2
"""

from __future__ import annotations

import hashlib
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from selfdisc_gym.agents import checks, storage
from selfdisc_gym.agents.evaluation import records as records_io
from selfdisc_gym.agents.evaluation.episode import load_snapshots
from selfdisc_gym.agents.evaluation.eval_env import make_env as make_env  # re-exported: its old home
from selfdisc_gym.agents.evaluation.parallel import run_all
from selfdisc_gym.agents.evaluation.plan import (
    DEFAULT_SCENES,
    DEFAULT_STEPS,
    PAPER,
    expand_range,
    parse_seeds,
    plan_scenes,
)
from selfdisc_gym.agents.fields import option
from selfdisc_gym.agents.policies import BUILTIN, NAMES, model_path, policy_name

from selfdisc_gym.files import read_bytes, read_text

__all__ = ["DEFAULT_SCENES", "EvalSettings", "evaluate", "parse_policies", "parse_scenes", "parse_seeds"]

ILLUSION = "illusion"
#: Largest ``--notes`` file read (bytes).
MAX_NOTES_BYTES = 1 << 20


@dataclass(frozen=True)
class EvalSettings:
    """One `selfdisc eval`; each field is an option (its help below), parsed and checked by `evaluate`."""

    out: str = option("results", "output directory")
    scenes: str | None = option(
        None,
        f"comma-separated scenes, ranges (proc-val-0..proc-val-9) or scene files (.json); none: {DEFAULT_SCENES} "
        "unless --suite is given",
        parse=str,
    )
    suite: str | None = option(
        None,
        "comma-separated suites run whole: paper, proc-train, proc-val, proc-test, proc-clutter-train, "
        "proc-clutter-val, proc-clutter-test, or a range (proc-val:0..19)",
        parse=str,
    )
    limit: int | None = option(None, "run only the first N scenes of each --suite", parse=int)
    suite_policy: str | None = option(
        None, "comma-separated policies of --policy run on the --suite scenes; none: all of them", parse=str
    )
    seeds: str | None = option(
        None, "a count N (seeds 0..N-1) or a comma-separated list; none: 3 per scene, 1 per procedural scene", parse=str
    )
    steps: int | None = option(
        None,
        "steps per run, for every scene; none: each scene's suite's own (1,800 for proc-clutter-*), else 900 "
        "(30 s at the registered 30 Hz, its time limit)",
        parse=int,
    )
    policy: str = option(
        "naive",
        f"comma-separated: {', '.join(NAMES)} (the registered policies) or "
        "a saved SB3 model path; the first makes the Fig. 7 table",
    )
    resume: bool = option(False, "skip runs already saved in OUT/runs/")
    no_illusion: bool = option(False, "skip the illusion scene")
    report_name: str = option("results.md", "name of the Markdown report in OUT")
    ray: bool = option(False, "run every (scene, seed, policy) as a Ray task: a local cluster, or RAY_ADDRESS's")
    ray_workers: int = option(0, "with --ray, at most this many runs at once (0: one per CPU of the cluster)")
    notes: str | None = option(None, "a Markdown file appended to the report as hand-written notes", parse=str)


def parse_scenes(text: str) -> list[str]:
    """ "paper-1..paper-10" ranges and comma-separated names -> list of scene names (`plan.plan_scenes` also
    reads scene files and suites and checks the names)."""
    scenes: list[str] = []
    for item in (s.strip() for s in text.split(",")):
        if item:
            scenes += expand_range(item, "--scenes")
    if not scenes:
        raise ValueError(f"--scenes: expected at least one scene name, got {text!r}")
    return list(dict.fromkeys(scenes))


def parse_policies(text: str) -> list[tuple[str, str]]:
    """Comma-separated specs -> (name, spec); a builtin or shipped policy is its own name, a model file is
    "learned" ("learned_2" for a second one)."""
    specs = [s.strip() for s in text.split(",") if s.strip()]
    if not specs:
        raise ValueError(f"--policy: expected {', '.join(NAMES)} or a model path, got {text!r}")
    out: list[tuple[str, str]] = []
    for spec in dict.fromkeys(specs):
        name = policy_name(spec)
        if name == "learned" and model_path(spec) is None:
            raise ValueError(
                f"--policy: {spec!r} is neither one of {list(NAMES)} nor an existing model file "
                "(expected the path of a .zip saved by `selfdisc train`)"
            )
        n = sum(1 for nm, _ in out if nm.split("_")[0] == name)
        out.append((name if n == 0 else f"{name}_{n + 1}", spec))
    return out


def _command(args: EvalSettings) -> str:
    parts = ["selfdisc eval", f"--out {args.out}"]
    if args.scenes is not None or not args.suite:
        parts.append(f"--scenes {args.scenes or DEFAULT_SCENES}")
    if args.suite:
        parts.append(f"--suite {args.suite}")
    if args.limit is not None:
        parts.append(f"--limit {args.limit}")
    if args.suite_policy:
        parts.append(f"--suite-policy {args.suite_policy}")
    if args.seeds is not None or not args.suite:
        parts.append(f"--seeds {args.seeds or 3}")
    if args.steps is not None:
        parts.append(f"--steps {args.steps}")
    parts.append(f"--policy {args.policy}")
    if args.no_illusion:
        parts.append("--no-illusion")
    if args.report_name != "results.md":
        parts.append(f"--report-name {args.report_name}")
    if args.notes:
        parts.append(f"--notes {args.notes}")
    return " ".join(parts)


def policy_digest(spec: str) -> str | None:
    """SHA-256 of a model file named by ``spec`` (None for a builtin policy): a saved run is resumed only
    for the very model that made it, not for another file at the same path."""
    path = None if spec in BUILTIN else model_path(spec)
    if path is None:
        return None
    from selfdisc_gym.agents.policies.model_file import MAX_MODEL_BYTES

    digest = hashlib.sha256(read_bytes(path, MAX_MODEL_BYTES, f"--policy {spec}"))
    return digest.hexdigest()


#: Draws the figures: (figure directory, paper runs, snapshots, illusion runs, runs by policy) -> paths written.
Draw = Callable[[str, Sequence[dict[str, Any]], dict[str, Any], Sequence[dict[str, Any]], dict[str, Any]], list[str]]


def evaluate(args: EvalSettings, draw: Draw | None = None) -> int:
    """Run the plan of ``args``, write the runs, results.json and the report.

    ``draw`` makes the figures (the command line passes `selfdisc_gym.agents.pictures.plots.make_all`);
    None draws none. The evaluation itself imports neither the pictures nor the training.
    """
    t_start = time.perf_counter()
    notes = ""
    if args.notes:
        notes = read_text(args.notes, MAX_NOTES_BYTES, f"--notes {args.notes}")
    if args.steps is not None:
        checks.integer(args.steps, "--steps", 1, checks.MAX_STEPS)
    report_path = storage.inside(args.out, args.report_name, "--report-name")
    # every scene checked before a run
    planned = plan_scenes(args.scenes, args.suite, args.limit, args.seeds, args.steps)
    policies = parse_policies(args.policy)
    on_suites = _suite_policies(args, policies)
    with storage.owned(args.out, "--out"):  # one evaluation at a time writes into --out
        return _evaluate(args, draw, t_start, notes, report_path, planned, policies, on_suites)


def _evaluate(
    args: EvalSettings,
    draw: Draw | None,
    t_start: float,
    notes: str,
    report_path: Any,
    planned: list[Any],
    policies: list[tuple[str, str]],
    on_suites: set[str],
) -> int:
    from selfdisc_gym.agents.evaluation import report
    from selfdisc_gym.agents.evaluation.markdown import markdown

    by_name = {p.name: p for p in planned}
    # the main scenes make the paper's sections (layers, discovery, policies): those of --scenes, else all
    named = None if args.scenes is None else {p.name for p in plan_scenes(args.scenes)}
    main = planned if named is None else [p for p in planned if p.name in named]
    scenes = [p.name for p in main]
    seeds = list(dict.fromkeys(sd for p in main for sd in p.seeds))
    runs_dir = os.path.join(args.out, "runs")
    fig_dir = os.path.join(args.out, "figures")
    os.makedirs(runs_dir, exist_ok=True)
    stale = [n for d in (args.out, runs_dir, fig_dir) for n in storage.remove_stale(d)]
    if stale:
        print(f"removed {len(stale)} temporary files of an interrupted write: {', '.join(stale[:3])}")

    plan: list[tuple[str, int, str, str, bool]] = []  # scene, seed, name, spec, keep frames
    runs_on = {
        p.name: [n for n, _ in policies if n in on_suites or (named is not None and p.name in named)] for p in planned
    }
    for name, spec in policies:
        for p in planned:
            if name in runs_on[p.name]:
                plan += [
                    (p.name, sd, name, spec, name == runs_on[p.name][0] and sd == p.seeds[0] and p in main)
                    for sd in p.seeds
                ]
    # the illusion scene (Sec. V-C) goes with the paper scenes, with the first policy and their seeds
    ill_seeds = (
        [] if args.no_illusion else list(dict.fromkeys(sd for p in planned if p.suite == PAPER for sd in p.seeds))
    )
    if ill_seeds:
        name, spec = policies[0]
        keys = {records_io.run_key(sc, sd, nm) for sc, sd, nm, _, _ in plan}
        plan += [
            (ILLUSION, sd, name, spec, sd == ill_seeds[0])
            for sd in ill_seeds
            if records_io.run_key(ILLUSION, sd, name) not in keys
        ]
        by_name.setdefault(ILLUSION, plan_scenes(ILLUSION, steps=args.steps)[0])

    records: dict[str, dict[str, Any]] = {}
    digests = {spec: policy_digest(spec) for _, spec in policies}  # once per model file
    todo = []
    for scene, seed, name, spec, frames in plan:
        key = records_io.run_key(scene, seed, name)
        path = os.path.join(runs_dir, key + ".json")
        specs = by_name[scene].specs
        expect = {"key": key, "scene": scene, "seed": seed, "policy": name, "policy_spec": spec}
        steps = by_name[scene].steps
        expect |= {"policy_digest": digests[spec], "steps_requested": steps, "scene_specs": specs}
        done = records_io.load_record(path, expect, frames) if args.resume else None
        if done is not None:
            records[key] = done
        else:
            # a file's scene: its specs make the run reproducible (kept in the record)
            extra = {} if specs is None else {"scene_file": by_name[scene].file, "scene_specs": specs}
            todo.append((key, path, scene, seed, name, spec, frames, by_name[scene].target, extra, steps))

    if todo:  # every policy is built (a model file read and matched to an env) before the first run
        from selfdisc_gym.agents.policies import make_policy

        check_env = make_env(max(by_name[run[2]].steps for run in todo))
        try:
            for _, spec in dict.fromkeys(policies):
                make_policy(spec, check_env, 0)
        finally:
            check_env.close()

    note = f"resuming: {len(records)} of {len(plan)} runs already saved in {runs_dir}" if records else ""
    records.update(run_all(todo, DEFAULT_STEPS, digests, use_ray=args.ray, workers=args.ray_workers, note=note))

    on_main = [
        n for n, _ in policies if all(n in runs_on[p.name] for p in main)
    ]  # the policies run on every main scene
    paper_runs = [records[records_io.run_key(p.name, sd, on_main[0])] for p in main for sd in p.seeds]
    illusion_runs = [records[records_io.run_key(ILLUSION, sd, policies[0][0])] for sd in ill_seeds]
    by_policy = {
        name: [records[records_io.run_key(p.name, sd, name)] for p in main for sd in p.seeds] for name in on_main
    }
    suites: dict[str, dict[str, list[dict[str, Any]]]] = {}
    for p in planned:
        for name in runs_on[p.name]:
            suites.setdefault(p.suite, {}).setdefault(name, []).extend(
                records[records_io.run_key(p.name, sd, name)] for sd in p.seeds
            )
    snapshots = {}
    for scene, seed, name, _spec, frames in plan:
        key = records_io.run_key(scene, seed, name)
        npz = os.path.join(runs_dir, key + ".frames.npz")
        if frames and os.path.exists(npz):
            snapshots[key] = load_snapshots(npz)
    written = draw(fig_dir, paper_runs, snapshots, illusion_runs, by_policy) if draw is not None else []
    settings = {
        "command": _command(args),
        "scenes": scenes,
        "seeds": seeds,
        "steps": max(p.steps for p in main),
        "suite_steps": {sn: sorted({p.steps for p in planned if p.suite == sn}) for sn in suites},
        "policies": [spec for _, spec in policies],
        "suites": {sn: [p.name for p in planned if p.suite == sn] for sn in suites},
        "n_runs_paper": len(paper_runs),
        "planned_runs": len(plan),
        "resumed_runs": len(plan) - len(todo),
        "eval_wall_s": round(time.perf_counter() - t_start, 1),
    }
    results = report.aggregate(paper_runs, illusion_runs, by_policy, settings, suites=suites)
    report.write_json(os.path.join(args.out, "results.json"), results)
    text = markdown(results, settings["command"], written, notes, rate=int(paper_runs[0]["sample_every"]))
    report.write_text(str(report_path), text)
    short = [k for k, t in results["targets"].items() if not t["met"]]
    print(
        f"wrote {os.path.join(args.out, 'results.json')}, {os.path.join(args.out, args.report_name)} and "
        f"{len(written)} figures in {fig_dir} ({settings['eval_wall_s']:.0f} s)"
    )
    d = results["discovery"]
    print(
        f"discovery: {d['discovered']} of {d['total']}, false {d['false']}; "
        f"short of the paper on: {', '.join(short) if short else 'nothing'}"
    )
    for suite_name, per in results["suites"].items():
        for name, f in per.items():
            print(f"suite {suite_name}, {name}: {f['discovered']} of {f['usable']} discovered, {f['false']} false")
    return 0


def _suite_policies(args: EvalSettings, policies: list[tuple[str, str]]) -> set[str]:
    """The names of the policies run on the scenes of ``--suite`` (``--suite-policy``, a subset of ``--policy``)."""
    names = {n for n, _ in policies}
    if not args.suite_policy:
        return names
    if not args.suite:
        raise ValueError("--suite-policy: applies to the scenes of --suite; give --suite")
    chosen = set()
    for item in (s.strip() for s in args.suite_policy.split(",")):
        match = [n for n, spec in policies if item in (n, spec)]
        if not match:
            raise ValueError(
                f"--suite-policy: {item!r} is not one of --policy ({', '.join(spec for _, spec in policies)})"
            )
        chosen.update(match)
    return chosen
