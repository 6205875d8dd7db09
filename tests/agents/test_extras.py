"""`agents/extras.py`: a missing optional dependency is reported with the extra that installs it."""

from __future__ import annotations

import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.extras import EXTRAS, MissingExtra, missing, require


def test_require_names_the_missing_modules_and_the_extra() -> None:
    require("train", "selfdisc train", ("numpy",))  # installed: no error
    with pytest.raises(
        MissingExtra, match=r"selfdisc demo needs no_such_module_x, .*pip install 'selfdisc-gym\[video\]'"
    ):
        require("video", "selfdisc demo", ("numpy", "no_such_module_x"))
    assert missing(["numpy", "no_such_module_x", "no_such_parent.child"]) == [
        "no_such_module_x",
        "no_such_parent.child",
    ]
    with pytest.raises(ValueError, match="extra: expected one of .*'gpu'"):
        require("gpu", "x")
    assert set(EXTRAS) == {"train", "video", "ray", "zoo"}


def test_cli_reports_a_missing_extra_as_a_usage_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import selfdisc_gym.agents.extras as extras

    monkeypatch.setitem(extras.EXTRAS, "train", ("no_such_module_x",))
    assert cli.main(["train", "--timesteps", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("selfdisc train: error: selfdisc train needs no_such_module_x") and "[train]" in err
