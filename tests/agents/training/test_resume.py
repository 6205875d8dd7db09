"""``selfdisc train --resume-from CHECKPOINT``: the run goes on from the checkpoint's weights and steps."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path
from typing import Any

import pytest
import torch
from selfdisc_gym.agents.policies.model_file import read_model_file
from selfdisc_gym.agents.training.settings import TrainSettings
from selfdisc_gym.agents.training.train import resumable, train

_TESTS = Path(__file__).resolve().parent / "test_train.py"
_SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "hostile_inputs.py"


def _synthetic() -> Any:
    spec = importlib.util.spec_from_file_location("train_tests", _TESTS)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.synthetic_factory


synthetic_factory = _synthetic()


def _hostile() -> Any:
    spec = importlib.util.spec_from_file_location("hostile_inputs", _SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


hostile = _hostile()


def _settings(out: Path, timesteps: int, **changes: Any) -> TrainSettings:
    base = TrainSettings(
        timesteps=timesteps,
        out=out,
        n_envs=1,
        action="joint",
        action_repeat=2,
        eval_freq=0,
        checkpoint_freq=64,
        eval_steps=20,
        eval_scenes=("held-out",),
        eval_seeds=(7,),
        progress_bar=False,
        hyperparams=(("n_steps", 32), ("batch_size", 32), ("n_epochs", 1)),
    )
    return dataclasses.replace(base, **changes)


def test_resume_continues_from_the_checkpoint(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    first = tmp_path / "first"
    train(_settings(first, 128), factory=synthetic_factory, eval_factory=synthetic_factory)
    checkpoint = first / "checkpoints" / "ppo_64_steps.zip"
    saved = read_model_file(checkpoint)
    assert saved.data["num_timesteps"] == 64 and saved.meta["settings"]["timesteps"] == 128

    resumed = tmp_path / "resumed"
    seen: dict[str, Any] = {}

    from selfdisc_gym.agents.policies import model_file

    restore = model_file.restore

    def spy(model: Any, file: Any) -> None:  # the weights right after the restore
        restore(model, file)
        seen["weights"] = {k: v.clone() for k, v in model.policy.state_dict().items()}
        seen["steps"] = model.num_timesteps

    monkeypatch.setattr(model_file, "restore", spy)
    summary = train(
        _settings(resumed, 160), factory=synthetic_factory, eval_factory=synthetic_factory, resume_from=checkpoint
    )
    assert seen["steps"] == 64
    assert all(torch.equal(seen["weights"][k], v) for k, v in saved.params["policy"].items())
    assert summary["timesteps"] == 160 and summary["resumed_from"] == {"path": str(checkpoint), "timesteps": 64}
    names = sorted(p.name for p in (resumed / "checkpoints").glob("*.zip"))
    assert names == ["ppo_128_steps.zip", "ppo_160_steps.zip"]  # counted on from 64, not from 0
    assert json.loads((resumed / "train.json").read_text())["timesteps"] == 160


def test_resume_refuses_other_settings_and_no_more_steps(tmp_path: Path) -> None:
    out = tmp_path / "run"
    train(_settings(out, 64), factory=synthetic_factory, eval_factory=synthetic_factory)
    checkpoint = out / "model.zip"
    with pytest.raises(ValueError, match=r"trained with action_repeat = 2, this run has 3"):
        resumable(checkpoint, _settings(out, 128, action_repeat=3))
    with pytest.raises(ValueError, match=r"already holds 64 steps.*got 64"):
        resumable(checkpoint, _settings(out, 64))
    with pytest.raises(ValueError, match="no model file"):
        resumable(out / "missing.zip", _settings(out, 128))
    assert resumable(checkpoint, _settings(tmp_path / "elsewhere", 128)).data["num_timesteps"] == 64


def _recorded_settings(path: Path, **changes: Any) -> TrainSettings:
    """The `TrainSettings` a checkpoint records (lists back to tuples), with ``changes``."""

    def tuples(value: Any) -> Any:
        return tuple(tuples(v) for v in value) if isinstance(value, list) else value

    recorded = read_model_file(path).meta["settings"]
    names = {f.name for f in dataclasses.fields(TrainSettings)}
    return dataclasses.replace(TrainSettings(**{k: tuples(v) for k, v in recorded.items() if k in names}), **changes)


def test_a_checkpoints_numbers_are_checked_against_the_run(tmp_path: Path) -> None:
    """Negative, infinite or 10^30 steps, more episodes than steps, another learning rate, frames per decision,
    observed keys or reach option: refused, one line naming the file and the field (the shipped slot-clone
    model, a checkpoint of a recorded run, stands for any)."""
    from selfdisc_gym.agents.policies import shipped_model

    source = Path(shipped_model("slot-clone"))
    settings = _recorded_settings(source, timesteps=2000)
    assert resumable(source, settings).data["num_timesteps"] == 0  # the genuine file resumes
    fields = {
        "timesteps-negative": "num_timesteps must be an integer in 0..",
        "timesteps-float": "num_timesteps must be an integer in 0..",
        "timesteps-inf": "'num_timesteps' must be a finite number",
        "timesteps-huge": "num_timesteps must be an integer in 0..",
        "episodes-over": "_episode_num 1 is more episodes than its 0 steps",
        "n-updates-text": "_n_updates must be an integer",
        "learning-rate": "trained with learning_rate = 0.5, this run has 0.0003",
        "learning-rate-nan": "'learning_rate' must be a finite number",
        "repeat-other": "trained with selfdisc.action_repeat = 8, this run has 1",
        "keys-other": "trained with selfdisc.observation_keys = ['objects']",
        "config-other": "trained with selfdisc.reach.max_frames = 7, this run has 180",
        "config-nan": "'selfdisc.reach.max_frames' must be a finite number",
    }
    cases = hostile.broken_checkpoints(source, tmp_path)
    assert set(cases) == set(fields)
    for name, (path, what) in cases.items():
        with pytest.raises(ValueError) as error:
            resumable(path, settings)
        message = str(error.value)
        assert fields[name] in message and str(path) in message and "\n" not in message, (what, message)
