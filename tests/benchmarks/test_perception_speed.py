"""benchmarks/perception_speed.py --against: the A/B of two checkouts' stacks on the same frames."""

from __future__ import annotations

import importlib.util
import re
import shutil
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]
ARGS = ["--sizes", "160x120", "--steps", "40", "--repeats", "1"]


def bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("perception_speed", ROOT / "benchmarks" / "perception_speed.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_against_itself_the_outputs_are_equal_and_a_changed_default_is_caught(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    b = bench()
    b.main([*ARGS, "--against", str(ROOT)])
    out = capsys.readouterr().out
    line = re.search(
        r"against .*: ([0-9.]+) ms/frame \(this / against = ([0-9.]+), median of the frames' ratios ([0-9.]+)\); "
        r"outputs (.*)",
        out,
    )
    assert line is not None, out
    assert float(line.group(1)) > 0 and float(line.group(2)) > 0 and float(line.group(3)) > 0
    assert line.group(4).startswith("equal on every frame (")
    # a checkout whose segmentation has three more hue bins: its outputs differ
    shutil.copytree(ROOT / "wrappers", tmp_path / "wrappers", ignore=shutil.ignore_patterns("__pycache__"))
    source = tmp_path / "wrappers" / "attention_config.py"
    text = source.read_text()
    assert "hue_bins: int = " in text
    source.write_text(re.sub(r"hue_bins: int = (\d+)", lambda m: f"hue_bins: int = {int(m.group(1)) + 3}", text))
    b.main([*ARGS, "--against", str(tmp_path)])
    assert "outputs DIFFER (not a speed-only change)" in capsys.readouterr().out


def test_against_a_folder_without_the_package_names_it(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="has no wrappers/__init__.py"):
        bench().main([*ARGS, "--against", str(tmp_path)])
    with pytest.raises(SystemExit):
        bench().main(["--repeats", "0"])
