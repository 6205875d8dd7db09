"""`selfdisc train --seeds 0,1,2 [--grid name=v1|v2 ...]`: a sweep of trainings as a Ray Tune experiment.

Every combination of a training seed and the grid's hyperparameter values is one Tune trial that runs
`training/train.py`'s `train` with the command's other settings, the trial's ``seed`` and the grid's
values as ``--hp`` overrides, into ``OUT/<trial>/`` (``seed0``, ``seed1_n_epochs=5``, ...): exactly what
``selfdisc train --seed S --hp name=value --out OUT/<trial>`` writes there. Each trial asks Tune for
``--trial-cpus`` CPUs (default: ``--n-envs``, one per worker), so trials run side by side as far as the
cluster allows. Ray is a local cluster on this machine, or the cluster ``RAY_ADDRESS`` names (there
``OUT`` must be a folder every node can write). Tune keeps its own state in ``OUT/tune/`` (CSV and JSON
results; no TensorBoard files of its own, whose hint would name Ray's session folder: the sweep prints
``tensorboard --logdir OUT``, where every trial's training writes ``OUT/<trial>/tb/``); at the end
``OUT/sweep.json`` holds every trial's settings, command and held-out discovery, and a table is printed.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfdisc_gym.agents.fields import integers, literal_pair, option
from selfdisc_gym.agents.storage import write_json
from selfdisc_gym.agents.training.settings import TrainSettings, command_for, jsonable

#: Ray Tune's switch for the loggers it adds by itself (CSV, JSON, TensorBoard).
_NO_AUTO_LOGGERS = "TUNE_DISABLE_AUTO_CALLBACK_LOGGERS"
#: What each trial reports to Tune (from the training's final held-out evaluation).
METRICS = ("discovered", "total", "false", "median_steps_to_all", "timesteps", "wall_seconds")


def grid_axis(text: str) -> tuple[str, tuple[Any, ...]]:
    """ "name=v1|v2|..." -> (name, (v1, v2, ...)), each value a Python literal; at least one value."""
    name, sep, values = text.partition("=")
    if not sep or not name.strip() or not values.strip():
        raise ValueError(f"--grid: expected name=value1|value2|..., got {text!r}")
    try:
        parsed = tuple(literal_pair(f"{name}={v}")[1] for v in values.split("|"))
    except ValueError as error:
        raise ValueError(f"--grid {text!r}: {error}") from error
    if len(set(map(repr, parsed))) != len(parsed):
        raise ValueError(f"--grid {text!r}: expected distinct values")
    return name.strip(), parsed


def _show_axis(axis: tuple[str, tuple[Any, ...]]) -> str:
    return f"{axis[0]}=" + "|".join(repr(v).replace(" ", "") for v in axis[1])


@dataclass(frozen=True)
class SweepSettings:
    """The sweep options of `selfdisc train`; with neither ``seeds`` nor ``grid`` there is no sweep."""

    seeds: tuple[int, ...] = option((), "a Ray Tune sweep over these training seeds, comma-separated", parse=integers)
    grid: tuple[tuple[str, tuple[Any, ...]], ...] = option(
        (),
        "a Ray Tune sweep over hyperparameter values name=v1|v2 (Python literals, as --hp); repeat for several",
        parse=grid_axis,
        repeat=True,
        show=_show_axis,
    )
    trial_cpus: int = option(0, "with --seeds or --grid, CPUs per trial (0: --n-envs)")

    @property
    def active(self) -> bool:
        return bool(self.seeds or self.grid)


def trial_name(seed: int, values: dict[str, Any]) -> str:
    """The trial's folder under OUT: ``seed<S>`` and each grid value, e.g. ``seed1_n_epochs=5``."""
    parts = [f"seed{seed}"] + [f"{k}={v!r}" for k, v in values.items()]
    return re.sub(r"[^\w.=+-]", "", "_".join(parts))


def trial_settings(base: TrainSettings, seed: int, values: dict[str, Any]) -> TrainSettings:
    """``base`` with the trial's seed, the grid's values as the last hyperparameter overrides, its folder."""
    return dataclasses.replace(
        base,
        seed=int(seed),
        hyperparams=tuple(base.hyperparams) + tuple(values.items()),
        out=Path(base.out).absolute() / trial_name(seed, values),
        progress_bar=False,
    )


def _trainable(config: dict[str, Any], base: TrainSettings) -> None:
    """One Tune trial: train with the trial's settings, report the held-out result."""
    from ray import tune
    from selfdisc_gym.agents.training.train import train

    settings = trial_settings(base, config["seed"], dict(config.get("hp", {})))
    summary = train(settings)
    result = summary["eval"] or {}
    metrics = {k: result.get(k) for k in METRICS[:4]}
    metrics.update(timesteps=summary["timesteps"], wall_seconds=round(summary["wall_seconds"], 1))
    metrics["out"] = str(settings.out)
    tune.report({k: v for k, v in metrics.items() if v is not None})


def check(base: TrainSettings, sweep: SweepSettings) -> None:
    """Refuse a sweep that could not run, before Ray starts."""
    if not sweep.active:
        raise ValueError("sweep: expected --seeds or --grid")
    if any(s < 0 for s in sweep.seeds):
        raise ValueError(f"--seeds: expected seeds >= 0, got {','.join(map(str, sweep.seeds))}")
    if len(set(sweep.seeds)) != len(sweep.seeds):
        raise ValueError(f"--seeds: expected distinct seeds, got {','.join(map(str, sweep.seeds))}")
    names = [name for name, _ in sweep.grid]
    if len(set(names)) != len(names):
        raise ValueError(f"--grid: each hyperparameter once, got {names}")
    if sweep.trial_cpus < 0:
        raise ValueError(f"--trial-cpus: expected 0 (--n-envs) or a positive number, got {sweep.trial_cpus}")
    from selfdisc_gym.agents.training.settings import hyperparams_for

    hyperparams_for(base)  # the algorithm exists


def run_sweep(base: TrainSettings, sweep: SweepSettings) -> list[dict[str, Any]]:
    """Run the sweep; write ``OUT/sweep.json`` (atomically) and return its trials, in grid order."""
    check(base, sweep)
    import ray
    from ray import tune
    from ray.tune.logger import CSVLoggerCallback, JsonLoggerCallback
    from selfdisc_gym.agents.evaluation.parallel import connect

    out = Path(base.out).absolute()
    out.mkdir(parents=True, exist_ok=True)
    seeds = list(sweep.seeds) or [base.seed]
    space: dict[str, Any] = {"seed": tune.grid_search(seeds)}
    if sweep.grid:
        space["hp"] = {name: tune.grid_search(list(values)) for name, values in sweep.grid}
    cpus = sweep.trial_cpus or max(1, base.n_envs)
    started = connect()
    print(f"TensorBoard: tensorboard --logdir {out} (each trial's training in {out}/<trial>/tb)")
    auto_loggers = os.environ.get(_NO_AUTO_LOGGERS)
    os.environ[_NO_AUTO_LOGGERS] = "1"  # Tune's own loggers are the two given: no TensorBoard files, no hint
    try:
        trainable = tune.with_resources(tune.with_parameters(_trainable, base=base), {"cpu": cpus})
        tuner = tune.Tuner(
            trainable,
            param_space=space,
            tune_config=tune.TuneConfig(num_samples=1),
            run_config=tune.RunConfig(
                name="sweep",
                storage_path=str(out / "tune"),
                verbose=1,
                callbacks=[CSVLoggerCallback(), JsonLoggerCallback()],
            ),
        )
        results = tuner.fit()
    finally:
        if auto_loggers is None:
            os.environ.pop(_NO_AUTO_LOGGERS, None)
        else:
            os.environ[_NO_AUTO_LOGGERS] = auto_loggers
        if started:
            ray.shutdown()
    trials = []
    for i in range(len(results)):
        result = results[i]
        if result.error is not None:
            raise RuntimeError(f"sweep: trial {result.config} failed: {result.error}")
        config, reported = result.config or {}, result.metrics or {}
        grid = dict(config.get("hp", {}))
        settings = trial_settings(base, config["seed"], grid)
        metrics = {k: reported.get(k) for k in METRICS}
        trials.append(
            {
                "trial": trial_name(config["seed"], grid),
                "seed": config["seed"],
                "grid": grid,
                "command": command_for(settings),
                "settings": jsonable(dataclasses.asdict(settings)),
                "result": metrics,
            }
        )
    trials.sort(key=lambda t: (seeds.index(t["seed"]), json.dumps(jsonable(t["grid"]), sort_keys=True)))
    write_json(out / "sweep.json", {"trials": trials}, allow_nan=True)  # atomic (agents/storage.py)
    return trials


def table(trials: list[dict[str, Any]]) -> str:
    """The sweep's trials as a plain-text table (one line each)."""
    lines = [f"{'trial':<32} {'discovered':>10} {'false':>5} {'median steps to all':>19} {'wall s':>7}"]
    for t in trials:
        r = t["result"]
        found = "-" if r["discovered"] is None else f"{r['discovered']}/{r['total']}"
        med = "-" if r["median_steps_to_all"] is None else str(r["median_steps_to_all"])
        lines.append(
            f"{t['trial']:<32} {found:>10} {r['false'] if r['false'] is not None else '-':>5} {med:>19} {r['wall_seconds']:>7}"
        )
    return "\n".join(lines)
