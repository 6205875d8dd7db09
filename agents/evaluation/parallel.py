"""Executing the runs of `selfdisc eval`: one after another in this process, or as Ray tasks.

A run is one (scene, seed, policy) of the plan (`Run`). Both executors produce the same record for a
run, save it as ``OUT/runs/<key>.json`` (and its ``.frames.npz`` when the run keeps frames) as soon as
it ends, atomically, so that ``--resume`` skips it later; the runs' records are identical between them
(a run depends only on its scene, seed, policy and number of steps, never on which process ran it or
what ran before), except for their wall-clock ``timing``.

- `run_serial`: one wrapped env, reset for every run (the default), with a progress bar over steps.
- `run_ray` (``selfdisc eval --ray``): every run is a Ray task (one CPU each) that builds its own env and
  returns its record and snapshots to this process, which writes them. Ray is started as a local cluster
  on this machine, or joins the cluster ``RAY_ADDRESS`` names (there selfdisc-gym must be installed on
  every node, at the same version); a cluster this module started is shut down at the end. ``workers``
  caps the runs in flight (0: as many as the cluster has CPUs). The progress bar counts finished runs.
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, NamedTuple

from selfdisc_gym.agents.evaluation.episode import Snapshots, run_episode, steps_per_second
from selfdisc_gym.agents.evaluation.eval_env import make_env


class Run(NamedTuple):
    """One run of the plan: its key, its record's path, the scene, seed and policy, and whether it keeps frames."""

    key: str
    path: str
    scene: str
    seed: int
    name: str
    spec: str
    frames: bool
    #: what ``env.reset`` takes as the scene (None: ``scene``, a name; else a file's object specs)
    target: Any = None
    #: fields the record gains after the run's own (e.g. a file scene's ``scene_file`` and ``scene_specs``)
    extra: Mapping[str, Any] | None = None
    #: the run's steps (None: the ``steps`` its executor is given for every run)
    steps: int | None = None

    def steps_or(self, steps: int) -> int:
        """This run's steps: its own, else ``steps``."""
        return steps if self.steps is None else self.steps


def execute(env: Any, run: Run, steps: int, digest: str | None, on_step: Any = None) -> tuple[dict, Snapshots | None]:
    """Run ``run`` on ``env`` (the perception-wrapped env) for ``steps`` steps: its record and snapshots."""
    from selfdisc_gym.agents.policies import make_policy

    policy = make_policy(run.spec, env, run.seed)
    snaps = Snapshots(steps_per_second(env)) if run.frames else None
    scene = run.scene if run.target is None else run.target
    rec = run_episode(env, policy, scene, run.seed, steps, on_step=on_step, snapshots=snaps)
    rec.update(
        {
            "key": run.key,
            "scene": run.scene,
            "seed": run.seed,
            "policy": run.name,
            "policy_spec": run.spec,
            "policy_digest": digest,
            "steps_requested": steps,
        }
    )
    rec.update(run.extra or {})
    return rec, snaps


def save(run: Run, rec: Mapping[str, Any], snaps: Snapshots | None) -> None:
    """Write the run's frames (if kept) and then its record, each atomically (``records.save_record``)."""
    from selfdisc_gym.agents.evaluation.records import save_record

    save_record(run.path, rec if isinstance(rec, dict) else dict(rec), snaps)


def run_serial(
    runs: Sequence[Run], steps: int, digests: Mapping[str, str | None], bar: Any
) -> Iterator[tuple[Run, dict]]:
    """The runs one after another on one env in this process; yields (run, record) as each is saved."""

    if not runs:
        return
    env = make_env(max(run.steps_or(steps) for run in runs))  # a run stops at its own steps
    try:
        for run in runs:
            bar.set_postfix_str(f"{run.scene} seed {run.seed} {run.name}")
            done_steps = [0]

            def tick(step: int, _obs: Any, _info: Any, _events: list, done_steps: list = done_steps) -> None:
                if step % 10 == 0:
                    bar.update(step - done_steps[0])
                    done_steps[0] = step

            rec, snaps = execute(env, run, run.steps_or(steps), digests[run.spec], on_step=tick)
            bar.update(run.steps_or(steps) - done_steps[0])
            save(run, rec, snaps)
            yield run, rec
    finally:
        env.close()


def _task(run: Run, steps: int, digest: str | None) -> tuple[dict, Snapshots | None]:
    """One run inside a Ray worker, on an env of its own."""
    import cv2

    cv2.setNumThreads(1)  # one CPU per task
    env = make_env(run.steps_or(steps))
    try:
        return execute(env, run, run.steps_or(steps), digest)
    finally:
        env.close()


def connect(num_cpus: int | None = None) -> bool:
    """Join the Ray cluster of ``RAY_ADDRESS``, or start a local one (``num_cpus``: None, all cores), unless
    Ray is already initialised here. True when this call started or joined it (the caller shuts it down)."""
    import ray

    if ray.is_initialized():
        return False
    address = os.environ.get("RAY_ADDRESS") or None
    kwargs: dict[str, Any] = {"address": address, "include_dashboard": False, "logging_level": logging.WARNING}
    if address is None:
        kwargs["num_cpus"] = num_cpus
    ray.init(**kwargs)
    return True


def run_ray(
    runs: Sequence[Run], steps: int, digests: Mapping[str, str | None], bar: Any, workers: int = 0
) -> Iterator[tuple[Run, dict]]:
    """The runs as Ray tasks, at most ``workers`` at once (0: no cap); yields (run, record) as each is saved."""
    if workers < 0:
        raise ValueError(f"--ray-workers: expected 0 (one run per CPU) or a positive number, got {workers}")
    if not runs:
        return
    import ray

    started = connect()
    task = ray.remote(num_cpus=1)(_task)
    pending: dict[Any, Run] = {}
    queue = list(runs)
    cap = workers or len(queue)
    try:
        while queue or pending:
            while queue and len(pending) < cap:
                run = queue.pop(0)
                pending[task.remote(run, steps, digests[run.spec])] = run
            (ref,), _ = ray.wait(list(pending), num_returns=1)
            run = pending.pop(ref)
            rec, snaps = ray.get(ref)
            save(run, rec, snaps)
            bar.set_postfix_str(f"{run.scene} seed {run.seed} {run.name}")
            bar.update(1)
            yield run, rec
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def run_all(
    runs: Sequence[Any],
    steps: int,
    digests: Mapping[str, str | None],
    *,
    use_ray: bool = False,
    workers: int = 0,
    note: str = "",
) -> dict[str, dict]:
    """Execute ``runs`` (`Run` or tuples of its fields) serially or with Ray, each for its own steps or
    else ``steps``; the records by key.

    ``note`` is written above the progress bar (e.g. how many runs were resumed).
    """
    from tqdm import tqdm

    plan = [Run(*r) for r in runs]
    if use_ray:
        bar = tqdm(total=len(plan), unit="run", desc="selfdisc eval (ray)", dynamic_ncols=True, mininterval=0.5)
    else:
        bar = tqdm(
            total=sum(r.steps_or(steps) for r in plan),
            unit="step",
            desc="selfdisc eval",
            dynamic_ncols=True,
            mininterval=0.5,
        )
    if note:
        bar.write(note)
    records: dict[str, dict] = {}
    try:
        done = run_ray(plan, steps, digests, bar, workers) if use_ray else run_serial(plan, steps, digests, bar)
        for run, rec in done:
            records[run.key] = rec
    finally:
        bar.close()
    return records
