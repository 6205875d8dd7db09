"""The `selfdisc train` and `selfdisc eval` options are generated from their settings dataclasses."""

from __future__ import annotations

import argparse
import dataclasses
import shlex
from pathlib import Path

import pytest
from selfdisc_gym.agents.cli import build_parser
from selfdisc_gym.agents.cli.options import settings_from
from selfdisc_gym.agents.evaluation.evaluate import EvalSettings
from selfdisc_gym.agents.fields import option_name
from selfdisc_gym.agents.training.settings import TrainSettings, command_for


def _parse(argv: list[str]) -> argparse.Namespace:
    return build_parser().parse_args(argv)


@pytest.mark.parametrize(("command", "cls"), [("train", TrainSettings), ("eval", EvalSettings)])
def test_every_settings_field_is_an_option_with_its_default(command: str, cls: type) -> None:
    args = _parse([command])
    assert settings_from(cls, args) == cls()
    parser_help = build_parser()._subparsers._group_actions[0].choices[command].format_help()
    for f in dataclasses.fields(cls):
        assert (f.metadata.get("flag") or option_name(f)) in parser_help, f.name


def test_train_options_parse_into_the_settings_and_command_for_reproduces_them() -> None:
    settings = TrainSettings(
        timesteps=64,
        out=Path("x/y"),
        scenes=("random", "paper-2"),
        eval_seeds=(3, 4),
        reward_terms=None,
        reward_weights=(("usable_info", 0.5),),
        hyperparams=(("n_steps", 64), ("policy_kwargs", {"net_arch": [8]})),
        progress_bar=False,
    )
    line = command_for(settings)
    assert line.startswith("selfdisc train ") and "--no-progress" in line and line.count("--hp") == 2
    assert settings_from(TrainSettings, _parse(shlex.split(line)[1:])) == settings


def test_a_bad_option_value_is_a_usage_error_naming_the_text(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit):
        _parse(["train", "--eval-seeds", "1,x"])
    assert "expected comma-separated integers, got '1,x'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        _parse(["train", "--hp", "n_steps"])
    assert "expected name=value" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["eval", "demo"])
def test_the_policy_help_lists_every_registered_policy(command: str, monkeypatch: pytest.MonkeyPatch) -> None:
    from selfdisc_gym.agents.policies import BUILTIN, NAMES, SHIPPED

    monkeypatch.setenv("COLUMNS", "1000")  # no wrapping inside a name such as random-reach
    parser = build_parser()._subparsers._group_actions[0].choices[command]
    (action,) = [a for a in parser._actions if "--policy" in a.option_strings]
    help_text = parser._get_formatter()._expand_help(action)
    assert set(NAMES) == set(BUILTIN) | set(SHIPPED)
    for name in NAMES:
        assert f"{name}," in help_text or f"{name} " in help_text, (command, name, help_text)
    assert "model" in help_text


def test_the_demo_says_it_takes_a_policy() -> None:
    demo = build_parser()._subparsers._group_actions[0].choices["demo"]
    assert "with naive motion" not in (demo.description or "")
    assert "policy" in (demo.description or "")
