"""benchmarks/eval_scaling.py runs end to end on a tiny plan and reports the ratio it prints."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_eval_scaling_prints_both_settings_and_their_ratio(capsys: pytest.CaptureFixture[str]) -> None:
    ray = pytest.importorskip("ray", reason="the [ray] extra")
    if ray.is_initialized():
        pytest.skip("the benchmark starts its own local cluster")
    spec = importlib.util.spec_from_file_location("eval_scaling", ROOT / "benchmarks" / "eval_scaling.py")
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    ratio = bench.main(["--runs", "2", "--steps", "20", "--repeats", "1"])
    out = capsys.readouterr().out
    assert "repeat 1, 1 worker:" in out and "repeat 1, 2 workers:" in out
    one, two = (
        float(x)
        for x in out.split("median: 1 worker ")[1].replace(" steps/s, 2 workers ", " ").split(" steps/s")[0].split()
    )
    assert one > 0 and two > 0 and ratio == pytest.approx(two / one, rel=1e-2)
    with pytest.raises(SystemExit, match="--runs: expected a positive number"):
        bench.main(["--runs", "0"])
