"""The scenes of `selfdisc eval`: suites, ranges and scene files; every error found before the first run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from selfdisc_gym.agents.evaluation import plan
from selfdisc_gym.agents.evaluation.evaluate import EvalSettings, evaluate
from selfdisc_gym.agents.evaluation.plan import plan_scenes, suite_of
from selfdisc_gym.agents.evaluation.records import RecordWarning

from selfdisc_gym import procedural
from selfdisc_gym.scenes import PAPER_SCENE_NAMES, scene_specs

RED = {"shape": "box", "size": [0.03, 0.03, 0.04], "rgba": [0.9, 0.1, 0.1, 1], "xy": [0.0, 0.05], "kind": "movable"}
POST = {"shape": "cylinder", "size": [0.03, 0.1], "rgba": [0.4, 0.4, 0.4, 1], "xy": [0.08, -0.1], "kind": "fixed"}


def _file(tmp_path: Path, name: str, data: object) -> str:
    path = tmp_path / name
    path.write_text(json.dumps(data))
    return str(path)


def test_without_options_the_paper_scenes_run_with_three_seeds() -> None:
    plan = plan_scenes(None)
    assert [p.name for p in plan] == list(PAPER_SCENE_NAMES)
    assert {p.suite for p in plan} == {"paper"} and {p.seeds for p in plan} == {(0, 1, 2)}
    assert all(p.target == p.name and p.specs is None for p in plan)


def test_a_suite_runs_whole_or_limited_or_a_range_with_one_seed_each() -> None:
    whole = plan_scenes(None, "proc-test")
    assert [p.name for p in whole] == [f"proc-test-{i}" for i in range(100)]
    assert {p.suite for p in whole} == {"proc-test"} and {p.seeds for p in whole} == {(0,)}
    assert [p.name for p in plan_scenes(None, "proc-val", limit=20)] == [f"proc-val-{i}" for i in range(20)]
    assert [p.name for p in plan_scenes(None, "proc-val:20..39")] == [f"proc-val-{i}" for i in range(20, 40)]
    assert [p.name for p in plan_scenes(None, "proc-val:20..39", limit=3)] == [
        "proc-val-20",
        "proc-val-21",
        "proc-val-22",
    ]
    paper = plan_scenes(None, "paper,proc-val:0..1", seeds="2")
    assert [p.suite for p in paper] == ["paper"] * 10 + ["proc-val"] * 2
    assert {p.seeds for p in paper} == {(0, 1)}  # --seeds applies to every scene


def test_scenes_and_suites_together_each_scene_once() -> None:
    plan = plan_scenes("paper-1,proc-val-0..proc-val-2", "proc-val:0..4")
    assert [p.name for p in plan] == ["paper-1", *(f"proc-val-{i}" for i in range(5))]
    assert [p.seeds for p in plan] == [(0, 1, 2)] + [(0,)] * 5
    assert (
        suite_of("paper-7") == "paper"
        and suite_of("proc-train-3") == "proc-train"
        and suite_of("illusion") == "illusion"
    )


def test_a_scene_file_is_its_own_suite_named_after_its_stem(tmp_path: Path) -> None:
    one = _file(tmp_path, "lone box.json", [RED])
    (scene,) = plan_scenes(one)
    assert scene.name == "lone_box" and scene.suite == "lone_box" and scene.file == one
    assert scene.specs is not None and scene.specs[0]["xy"] == [0.0, 0.05] and scene.seeds == (0, 1, 2)
    many = _file(tmp_path, "mine.json", {"two things": [RED, POST], "paper-3": "paper-3", "val": "proc-val-7"})
    plan = plan_scenes(many, seeds="4,9")
    assert [(p.name, p.suite) for p in plan] == [("two_things", "mine"), ("paper-3", "mine"), ("val", "mine")]
    assert plan[1].target == "paper-3" and plan[2].target == scene_specs("proc-val-7")
    assert {p.seeds for p in plan} == {(4, 9)}


@pytest.mark.parametrize(
    ("scenes", "suite", "limit", "message"),
    [
        ("paper-1,paper-11", None, None, r"--scenes: unknown scene 'paper-11'; known scenes: paper-1"),
        ("proc-val-100", None, None, r"--scenes: unknown scene 'proc-val-100'"),
        (
            "paper-3..paper-1",
            None,
            None,
            r"--scenes: expected a range like 'paper-1..paper-10', got 'paper-3..paper-1'",
        ),
        (None, "proc-vol", None, r"--suite: expected 'paper' or one of proc-train, proc-val, proc-test"),
        (None, "proc-val:5..100", None, r"--suite: expected a range of indices 'FIRST..LAST' within 0..99 after"),
        (None, "proc-val:9..3", None, r"got '9..3'"),
        (None, "proc-val", 0, r"--limit: expected a number of scenes >= 1 per suite, got 0"),
        ("paper-1", None, 5, r"--limit: applies to the scenes of --suite"),
        (",", None, None, r"--scenes: expected at least one scene name or scene file"),
    ],
)
def test_bad_names_and_ranges_name_the_option(
    scenes: str | None, suite: str | None, limit: int | None, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        plan_scenes(scenes, suite, limit)


def test_scene_file_errors_name_the_file_the_scene_and_the_object(tmp_path: Path) -> None:
    bad = _file(tmp_path, "bad.json", {"fine": [RED], "broken": [RED, {**POST, "size": [0.03, "x"]}]})
    with pytest.raises(ValueError) as err:
        plan_scenes(f"paper-1,{bad}")
    text = str(err.value)
    assert text.startswith(f"{bad}: scene 'broken': object 1: 'size'") and "[0.03, 'x']" in text
    missing = str(tmp_path / "nowhere.json")
    with pytest.raises(ValueError, match=r"nowhere.json: no such file"):
        plan_scenes(missing)
    a = _file(tmp_path, "a.json", {"same": [RED]})
    b = _file(tmp_path, "b.json", {"same": [POST]})
    with pytest.raises(ValueError, match=r"two different scenes are named 'same' \(.*a.json and .*b.json\)"):
        plan_scenes(f"{a},{b}")
    assert [p.name for p in plan_scenes(f"{a},{a}")] == ["same"]  # the very same scene twice runs once


def test_errors_are_found_before_the_first_run(tmp_path: Path) -> None:
    bad = _file(tmp_path, "bad.json", {"broken": [{**RED, "kind": "liquid"}]})
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=r"bad.json: scene 'broken': object 0: 'kind'"):
        evaluate(EvalSettings(out=str(out), scenes=f"paper-1,{bad}", steps=10))
    assert not out.exists()  # nothing was run or written
    with pytest.raises(ValueError, match=r"--scenes: unknown scene 'proc-test-100'"):
        evaluate(EvalSettings(out=str(out), suite="proc-val", scenes="proc-test-100", steps=10))
    assert not out.exists()


def test_a_file_scene_is_recorded_with_its_specs_and_resumed_only_for_the_same_specs(tmp_path: Path) -> None:
    scenes = _file(tmp_path, "one.json", {"box": [RED]})
    out = tmp_path / "out"
    settings = EvalSettings(out=str(out), scenes=scenes, seeds="1", steps=31, no_illusion=True, resume=True)
    assert evaluate(settings) == 0
    rec = json.loads((out / "runs" / "box__s0__naive.json").read_text())
    assert rec["scene"] == "box" and rec["scene_file"] == scenes and rec["scene_specs"][0]["xy"] == [0.0, 0.05]
    results = json.loads((out / "results.json").read_text())
    assert set(results["suites"]) == {"one"} and results["suites"]["one"]["naive"]["runs"] == 1
    assert results["illusion"] is None  # the illusion scene goes with the paper scenes
    assert evaluate(settings) == 0
    assert json.loads((out / "results.json").read_text())["settings"]["resumed_runs"] == 1
    _file(tmp_path, "one.json", {"box": [{**RED, "xy": [0.05, 0.0]}]})  # the same name, another scene
    with pytest.warns(RecordWarning, match="made with scene_specs"):  # named, then made again
        assert evaluate(settings) == 0
    again = json.loads((out / "runs" / "box__s0__naive.json").read_text())
    assert json.loads((out / "results.json").read_text())["settings"]["resumed_runs"] == 0
    assert again["scene_specs"][0]["xy"] == [0.05, 0.0]


def test_suite_policies_run_only_on_the_suite_scenes_they_are_given(tmp_path: Path) -> None:
    out = tmp_path / "out"
    settings = EvalSettings(
        out=str(out), scenes="paper-1", suite="proc-val:0..0", policy="naive,oracle", suite_policy="oracle"
    )
    settings = EvalSettings(**{**settings.__dict__, "seeds": "1", "steps": 31, "no_illusion": True})
    assert evaluate(settings) == 0
    runs = sorted(p.name for p in (out / "runs").glob("*.json"))
    assert runs == ["paper-1__s0__naive.json", "paper-1__s0__oracle.json", "proc-val-0__s0__oracle.json"]
    results = json.loads((out / "results.json").read_text())
    assert {k: list(v) for k, v in results["suites"].items()} == {"paper": ["naive", "oracle"], "proc-val": ["oracle"]}
    assert list(results["policies"]) == ["naive", "oracle"] and results["settings"]["scenes"] == ["paper-1"]
    assert "--suite-policy oracle" in results["settings"]["command"]
    with pytest.raises(ValueError, match=r"--suite-policy: 'random' is not one of --policy \(naive, oracle\)"):
        evaluate(EvalSettings(**{**settings.__dict__, "suite_policy": "random"}))
    with pytest.raises(ValueError, match=r"--suite-policy: applies to the scenes of --suite"):
        evaluate(EvalSettings(**{**settings.__dict__, "suite": None}))


def test_a_clutter_suite_runs_its_own_steps_unless_steps_are_given() -> None:
    mixed = plan_scenes("paper-1", "proc-clutter-val:0..1,proc-val:0..0")
    assert [(p.name, p.suite, p.steps) for p in mixed] == [
        ("paper-1", "paper", 900),
        ("proc-clutter-val-0", "proc-clutter-val", 1800),
        ("proc-clutter-val-1", "proc-clutter-val", 1800),
        ("proc-val-0", "proc-val", 900),
    ]
    assert {p.steps for p in plan_scenes("paper-1", "proc-clutter-test:0..0", steps=300)} == {300}
    assert [p.name for p in plan_scenes("proc-clutter-train-998..proc-clutter-train-999")] == [
        "proc-clutter-train-998",
        "proc-clutter-train-999",
    ]
    with pytest.raises(ValueError, match=r"within 0..99 after 'proc-clutter-val:'"):
        plan_scenes(None, "proc-clutter-val:0..100")


def test_each_run_is_made_and_resumed_with_its_scenes_steps(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(plan, "DEFAULT_STEPS", 30)  # short runs: the paper scene 30 steps, the clutter scene 40
    monkeypatch.setitem(procedural.EPISODE_STEPS, "proc-clutter-val", 40)
    out = tmp_path / "out"
    settings = EvalSettings(
        out=str(out), scenes="paper-1", suite="proc-clutter-val:3..3", seeds="1", no_illusion=True, resume=True
    )
    assert evaluate(settings) == 0
    for key, steps in (("paper-1__s0__naive", 30), ("proc-clutter-val-3__s0__naive", 40)):
        rec = json.loads((out / "runs" / f"{key}.json").read_text())
        assert (rec["n_steps"], rec["steps_requested"]) == (steps, steps), key
    results = json.loads((out / "results.json").read_text())
    assert "--steps" not in results["settings"]["command"]
    assert results["settings"]["suite_steps"] == {"paper": [30], "proc-clutter-val": [40]}
    assert results["suites"]["proc-clutter-val"]["naive"]["audc"] is not None
    assert "### proc-clutter-val (proc-clutter-val-3; 40 steps a run)" in (out / "results.md").read_text()
    assert evaluate(settings) == 0
    assert json.loads((out / "results.json").read_text())["settings"]["resumed_runs"] == 2
