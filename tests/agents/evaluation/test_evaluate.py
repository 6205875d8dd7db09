"""`selfdisc eval` and `selfdisc demo`: short real runs through the CLI, the files, the schema, --resume.

The full evaluation stays out of the suite: here one scene and the illusion scene, one seed, 60 steps.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.evaluation.episode import EpisodeScorer
from selfdisc_gym.agents.evaluation.evaluate import parse_policies, parse_scenes, parse_seeds
from selfdisc_gym.agents.evaluation.metrics import confusion_rows
from selfdisc_gym.agents.evaluation.report import aggregate

STEPS = 60
FIGURES = [
    "fig2_arm_moving.png",
    "fig3_self_usable.png",
    "fig4_discovery.png",
    "fig5_self_detection.png",
    "fig6_illusion.png",
]


def _eval(out: Path, *extra: str) -> int:
    return cli.main(["eval", "--out", str(out), "--scenes", "paper-1", "--seeds", "1", "--steps", str(STEPS), *extra])


@pytest.fixture(scope="module")
def eval_out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("eval")
    assert _eval(out) == 0
    return out


def _results(out: Path) -> dict:
    return json.loads((out / "results.json").read_text())


@pytest.mark.slow
def test_eval_writes_results_runs_and_figures(eval_out: Path) -> None:
    assert (eval_out / "results.md").read_text().startswith("# Results")
    for key in ("paper-1__s0__naive", "illusion__s0__naive"):
        rec = json.loads((eval_out / "runs" / f"{key}.json").read_text())
        assert rec["n_steps"] == STEPS and rec["scene"] == key.split("__")[0]
        assert (eval_out / "runs" / f"{key}.frames.npz").stat().st_size > 0
    for name in FIGURES:
        assert (eval_out / "figures" / name).stat().st_size > 1000, name
    md = (eval_out / "results.md").read_text()
    assert "60.59" in md and "one frame per second" in md  # the paper's figure beside ours, and the 1 Hz table


@pytest.mark.slow
def test_results_json_has_the_architecture_schema(eval_out: Path) -> None:
    r = _results(eval_out)
    for lvl in ("visual_field", "top_down", "protoobject"):
        layer = r["layers"][lvl]
        assert set(layer["self"]) == {"self", "out", "unknown"} and set(layer["out"]) == {"out", "self", "unknown"}
        for row in ("self", "out"):
            vals = list(layer[row].values())
            if None not in vals:
                assert sum(vals) == pytest.approx(100.0) and all(0 <= v <= 100 for v in vals)
        if lvl != "protoobject":
            for e in (layer["E_moving"], layer["E_still"]):
                assert e is None or 0.0 <= e <= 1.0
    assert "E_moving" not in r["layers"]["protoobject"]
    d = r["discovery"]
    rec = json.loads((eval_out / "runs" / "paper-1__s0__naive.json").read_text())
    assert d["total"] == sum(o["usable"] for o in rec["objects"]) > 0
    assert 0 <= d["discovered"] <= d["total"] and d["rate"] == pytest.approx(d["discovered"] / d["total"])
    assert isinstance(d["false"], int) and d["false"] >= 0
    assert isinstance(r["illusion"]["truck_usable"], bool) and isinstance(r["illusion"]["sticker_usable"], bool)
    assert set(r["policies"]["naive"]) >= {"discovery_rate", "median_steps_to_all", "false"}
    # one run: the table is that run's pooled counts, recomputed here
    for lvl in ("visual_field", "top_down", "protoobject"):
        rows = confusion_rows(np.array(rec["levels"][lvl]["counts"]))
        assert r["layers"][lvl]["self"]["self"] == pytest.approx(rows["self"]["self"])
        assert r["layers"][lvl]["out"]["out"] == pytest.approx(rows["out"]["out"])


@pytest.mark.slow
def test_resume_skips_saved_runs_and_reproduces_the_results(eval_out: Path) -> None:
    run_file = eval_out / "runs" / "paper-1__s0__naive.json"
    before = run_file.read_bytes(), os.stat(run_file).st_mtime_ns
    first = _results(eval_out)
    assert _eval(eval_out, "--resume") == 0
    after = _results(eval_out)
    assert (run_file.read_bytes(), os.stat(run_file).st_mtime_ns) == before
    assert after["settings"]["resumed_runs"] == 2
    assert after["layers"] == first["layers"] and after["discovery"] == first["discovery"]


@pytest.mark.slow
def test_same_seed_gives_the_same_scores(eval_out: Path, tmp_path: Path) -> None:
    assert _eval(tmp_path, "--no-illusion") == 0
    a = json.loads((eval_out / "runs" / "paper-1__s0__naive.json").read_text())
    b = json.loads((tmp_path / "runs" / "paper-1__s0__naive.json").read_text())
    for key in ("levels", "E", "arm_moving", "traces", "events", "objects"):
        assert a[key] == b[key], key
    assert _results(tmp_path)["illusion"] is None


def test_bad_arguments_raise_value_errors_naming_the_option(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="--seeds"):
        parse_seeds("0")
    with pytest.raises(ValueError, match="--seeds"):
        parse_seeds("a,b")
    with pytest.raises(ValueError, match="--scenes"):
        parse_scenes("paper-3..paper-1")
    with pytest.raises(ValueError, match="policy"):
        _eval(tmp_path, "--policy", str(tmp_path / "missing.zip"), "--no-illusion")
    assert parse_scenes("paper-1..paper-3,illusion") == ["paper-1", "paper-2", "paper-3", "illusion"]
    assert parse_seeds("3") == [0, 1, 2] and parse_seeds("7,") == [7]
    model = tmp_path / "a.zip"
    model.write_bytes(b"")
    assert parse_policies(f"naive,random,{model},slot-clone,{tmp_path / 'a.zip'}") == [
        ("naive", "naive"),
        ("random", "random"),
        ("learned", str(model)),
        ("slot-clone", "slot-clone"),  # a shipped model is reported under its name
    ]
    other = tmp_path / "b.zip"
    other.write_bytes(b"")
    assert parse_policies(f"{model},{other}") == [("learned", str(model)), ("learned_2", str(other))]


def _info(seg: np.ndarray, p: np.ndarray, moving: bool) -> dict:
    return {
        "seg": seg,
        "arm_moving": moving,
        "touching": [],
        "perception": {
            "pixel_self": p,
            "pixel_self_visual": p,
            "p_body_moving": 0.5,
            "p_touch": 0.0,
            "protoobjects": [],
        },
    }


def test_report_averages_rows_over_runs_and_samples_one_frame_per_second() -> None:
    seg = np.zeros((2, 2), np.int32)
    seg[0, :] = 1  # two self pixels, two out pixels
    good = np.array([[0.9, 0.9], [0.1, 0.1]], np.float32)  # all right: E = 1
    half = np.array([[0.9, 0.1], [0.1, 0.1]], np.float32)  # one self pixel missed: E = 1/2
    recs = []
    for frames in ([good, good], [half, good]):  # run 2: frame 1 half, frame 2 good
        sc = EpisodeScorer([], sample_every=2)
        for step, p in enumerate(frames, start=1):
            sc.update(step, _info(seg, p, moving=step == 1))
        rec = sc.result()
        rec.update(scene="s", seed=0, timing={"wall_s": 1.0, "steps_per_s": 2.0}, key="k")
        recs.append(rec)
    res = aggregate(recs, [], {"naive": recs}, {})
    td = res["layers"]["top_down"]
    # run 1: 100 % self found; run 2: 3 of 4 self pixel-frames = 75 %; mean 87.5 %, sd (ddof 1) 17.68
    assert td["self"]["self"] == pytest.approx(87.5)
    assert td["spread"]["self"]["self"] == pytest.approx(np.std([100, 75], ddof=1))
    assert td["E_moving"] == pytest.approx(0.75) and td["E_still"] == pytest.approx(1.0)
    # one frame per second = step 2 only, where both runs are perfect
    assert td["per_second"]["self"]["self"] == pytest.approx(100.0)
    assert td["per_second"]["E_moving"] is None and td["per_second"]["E_still"] == pytest.approx(1.0)
    assert res["discovery"]["total"] == 0 and res["discovery"]["rate"] is None


@pytest.mark.slow
def test_demo_writes_a_video_a_summary_and_an_account(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    assert cli.main(["demo", "--steps", "45", "--out", str(tmp_path)]) == 0
    videos = [p for p in tmp_path.iterdir() if p.name.startswith("demo.")]
    assert len(videos) == 1 and videos[0].suffix in (".gif", ".mp4") and videos[0].stat().st_size > 10_000
    assert (tmp_path / "summary.png").stat().st_size > 10_000
    out = capsys.readouterr().out
    assert "What the robot found" in out and "usable objects discovered" in out


def test_discovery_curve_pools_usable_objects_over_runs() -> None:
    from selfdisc_gym.agents.pictures.plots import discovery_curve

    runs = [
        {
            "objects": [
                {"usable": True, "discovered_step": 3},
                {"usable": True, "discovered_step": None},
                {"usable": False, "discovered_step": None},
            ]
        },
        {"objects": [{"usable": True, "discovered_step": 5}]},
    ]
    curve = discovery_curve(runs, 6)
    assert curve.shape == (6,)
    np.testing.assert_allclose(curve, [0, 0, 1 / 3, 1 / 3, 2 / 3, 2 / 3])
    assert not discovery_curve([{"objects": []}], 4).any()
