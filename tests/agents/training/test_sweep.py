"""`selfdisc train --seeds ... --grid ...` (agents/training/sweep.py): a Ray Tune sweep of real trainings.

Each trial must be exactly the training `selfdisc train --seed S --hp name=value` runs: the test trains
one of them directly and compares the learned weights.
"""

from __future__ import annotations

import contextlib
import io
import json
import zipfile
from collections.abc import Iterator
from pathlib import Path

import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.training.settings import TrainSettings
from selfdisc_gym.agents.training.sweep import SweepSettings, check, grid_axis, trial_name, trial_settings

TINY = ["--timesteps", "8", "--n-envs", "1", "--hp", "n_steps=8", "--hp", "batch_size=8", "--episode-steps", "60"]
TINY += ["--eval-scenes", "paper-6", "--eval-steps", "30", "--eval-freq", "0"]


def test_grid_axes_and_trial_names() -> None:
    assert grid_axis("n_epochs=1|2") == ("n_epochs", (1, 2))
    assert grid_axis("learning_rate=3e-4|1e-3") == ("learning_rate", (3e-4, 1e-3))
    assert grid_axis("net=[64]|[128,128]") == ("net", ([64], [128, 128]))
    for bad in ("n_epochs", "=1|2", "n_epochs=", "n_epochs=1|x y", "n_epochs=1|1"):
        with pytest.raises(ValueError, match="--grid"):
            grid_axis(bad)
    assert trial_name(2, {"n_epochs": 5, "gamma": 0.95}) == "seed2_n_epochs=5_gamma=0.95"
    assert trial_name(0, {"policy_kwargs": {"a": [1]}}) == "seed0_policy_kwargs=a1"
    base = TrainSettings(hyperparams=(("n_steps", 8),), out=Path("runs/x"))
    t = trial_settings(base, 3, {"n_steps": 16})
    assert t.seed == 3 and t.hyperparams == (("n_steps", 8), ("n_steps", 16)) and not t.progress_bar
    assert t.out == Path("runs/x").absolute() / "seed3_n_steps=16"


def test_bad_sweeps_are_refused_before_ray_starts() -> None:
    base = TrainSettings()
    for sweep, what in (
        (SweepSettings(), "--seeds or --grid"),
        (SweepSettings(seeds=(0, 0)), "distinct"),
        (SweepSettings(seeds=(-1,)), "seeds >= 0"),
        (SweepSettings(grid=(("gamma", (0.9,)), ("gamma", (0.95,)))), "each hyperparameter once"),
        (SweepSettings(seeds=(0,), trial_cpus=-2), "--trial-cpus"),
    ):
        with pytest.raises(ValueError, match=what):
            check(base, sweep)


@pytest.fixture(scope="module")
def sweep_out(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    ray = pytest.importorskip("ray", reason="the [ray] extra")
    from selfdisc_gym.agents.evaluation.parallel import connect

    started = connect(num_cpus=2)
    out = tmp_path_factory.mktemp("sweep")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert cli.main(["train", *TINY, "--seeds", "0,1", "--grid", "n_epochs=1|2", "--out", str(out)]) == 0
    # the one TensorBoard hint names OUT, where every trial's training logs (none into Ray's session folder)
    hints = [line for line in printed.getvalue().splitlines() if "--logdir" in line]
    assert hints == [
        f"TensorBoard: tensorboard --logdir {out.absolute()} (each trial's training in {out.absolute()}/<trial>/tb)"
    ]
    assert not list((out / "tune").rglob("events.out.tfevents.*")) and list(out.glob("seed0_*/tb/*/events.out.*"))
    yield out
    if started:
        ray.shutdown()


def _weights(model: Path) -> dict:
    import io

    import torch

    with zipfile.ZipFile(model) as z:
        return torch.load(io.BytesIO(z.read("policy.pth")), map_location="cpu")


@pytest.mark.slow
def test_sweep_runs_every_seed_and_grid_value_as_the_single_training(sweep_out: Path, tmp_path: Path) -> None:
    from selfdisc_gym.agents.training.train import train

    trials = json.loads((sweep_out / "sweep.json").read_text())["trials"]
    names = ["seed0_n_epochs=1", "seed0_n_epochs=2", "seed1_n_epochs=1", "seed1_n_epochs=2"]
    assert [t["trial"] for t in trials] == names
    for t in trials:
        summary = json.loads((sweep_out / t["trial"] / "train.json").read_text())
        assert summary["settings"]["seed"] == t["seed"] and summary["timesteps"] == t["result"]["timesteps"] == 8
        assert summary["settings"]["hyperparams"][-1] == ["n_epochs", t["grid"]["n_epochs"]]
        assert t["result"]["total"] == summary["eval"]["total"] >= 1  # the held-out evaluation ran
        assert "--hp n_epochs=" in t["command"] and ("--seed 1" in t["command"]) == (t["seed"] == 1)
    # the trial is the training `selfdisc train --seed 1 --hp n_epochs=2` runs, weight for weight
    import dataclasses

    from selfdisc_gym.agents.cli.train import settings_from_args

    base = settings_from_args(cli.build_parser().parse_args(["train", *TINY, "--out", str(sweep_out)]))
    single = dataclasses.replace(trial_settings(base, 1, {"n_epochs": 2}), out=tmp_path)
    assert dataclasses.replace(single, out=sweep_out / names[3]) == trial_settings(base, 1, {"n_epochs": 2})
    train(single)
    ours, theirs = _weights(sweep_out / names[3] / "model.zip"), _weights(tmp_path / "model.zip")
    assert ours.keys() == theirs.keys()
    for key in ours:
        assert (ours[key] == theirs[key]).all(), key
    other = _weights(sweep_out / names[2] / "model.zip")  # another grid value: other weights
    assert any(not (other[k] == ours[k]).all() for k in ours)
