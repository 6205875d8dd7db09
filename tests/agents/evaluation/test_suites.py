"""results.json's "suites" section and its tables, on runs scored from hand-made frames with known discoveries."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from selfdisc_gym.agents.evaluation.episode import EpisodeScorer
from selfdisc_gym.agents.evaluation.markdown import markdown
from selfdisc_gym.agents.evaluation.metrics import record_audc
from selfdisc_gym.agents.evaluation.report import aggregate, median_steps_to_all, suite_figures

#: one row of pixels: background, robot, then the objects labelled 2..5
SEG = np.array([[0, 1, 2, 3, 4, 5]], np.int32)
OBJECTS = [
    {"label": 2, "name": "red box", "kind": "movable", "usable": True},
    {"label": 3, "name": "ball", "kind": "movable", "usable": True},
    {"label": 4, "name": "post", "kind": "fixed", "usable": False},
    {"label": 5, "name": "print", "kind": "sticker", "usable": False},
]
STEPS = 8


def _run(scene: str, usable_at: dict[int, list[int]]) -> dict[str, Any]:
    """A scored run: at step s, a protoobject over the pixel of each label in ``usable_at[s]`` has P(usable) 0.9."""
    scorer = EpisodeScorer(OBJECTS, sample_every=4)
    p_self = np.where(SEG == 1, 0.9, 0.1).astype(np.float32)
    for step in range(1, STEPS + 1):
        protoobjects = [
            {"slot": k, "id": 10 * label + k, "mask": SEG == label, "p_self": 0.1, "p_usable": 0.9, "p_moving": 0.0}
            for k, label in enumerate(usable_at.get(step, []))
        ]
        info = {
            "seg": SEG,
            "arm_moving": False,
            "touching": [],
            "perception": {
                "pixel_self": p_self,
                "pixel_self_visual": p_self,
                "p_body_moving": 0.0,
                "p_touch": 0.0,
                "protoobjects": protoobjects,
            },
        }
        scorer.update(step, info)
    rec = scorer.result()
    rec.update(scene=scene, seed=0, key=scene, timing={"wall_s": 1.0, "steps_per_s": 8.0})
    return rec


@pytest.fixture
def runs() -> list[dict[str, Any]]:
    return [
        _run("proc-val-0", {2: [2], 3: [5], 4: [3]}),  # both usable by step 4; the sticker falsely usable
        _run("proc-val-1", {1: [2, 1], 5: [4], 6: [3]}),  # both by step 6; the robot and the fixed post
        _run("proc-val-2", {2: [2, 0], 3: [5], 7: [5]}),  # the ball never; the background, the sticker (once)
    ]


def test_suite_figures_total_the_runs(runs: list[dict[str, Any]]) -> None:
    f = suite_figures(runs)
    assert (f["discovered"], f["usable"], f["runs"], f["scenes"]) == (5, 6, 3, 3)
    assert f["discovery_rate"] == pytest.approx(5 / 6)
    assert f["false"] == 5  # 1 + 2 + 2: distinct wrong labels per run
    assert f["false_by_kind"] == {"robot": 1, "background": 1, "fixed": 1, "sticker": 2}
    assert f["median_steps_to_all"] == 6.0  # steps to all: 4, 6, never (infinitely long)


def test_audc_of_each_run_and_of_a_policy_from_the_records_discovery_steps(runs: list[dict[str, Any]]) -> None:
    # 8 steps, 2 usable: found at steps 2 and 4 -> (7 + 5) / 16; 1 and 6 -> (8 + 3) / 16; 2 and never -> 7 / 16
    assert [record_audc(r) for r in runs] == [0.75, 0.6875, 0.4375]
    assert suite_figures(runs)["audc"] == pytest.approx(30 / 48)
    assert suite_figures(runs[2:])["audc"] == 0.4375  # defined where steps to all is not
    paper = [_run("paper-1", {3: [2, 3]})]  # both at step 3: (6 + 6) / 16
    settings = {"scenes": ["paper-1"], "seeds": [0], "steps": STEPS, "policies": ["oracle"], "n_runs_paper": 1}
    res = aggregate(paper, [], {"oracle": paper}, settings, suites={"proc-val": {"oracle": runs}})
    assert res["policies"]["oracle"]["audc"] == res["discovery"]["audc"] == 0.75
    assert res["discovery"]["per_run"][0]["audc"] == 0.75
    assert res["suites"]["proc-val"]["oracle"]["audc"] == pytest.approx(0.625)
    md = markdown(res, "selfdisc eval", [], rate=4)
    assert "| paper-1 | 0 | 2 of 2 | - | 3 | 0.750 |" in md
    assert "| oracle | 100.0 % (2 of 2) | 3 | 0.750 | 0 |" in md


def test_the_median_counts_a_run_that_never_found_all_as_infinitely_long(runs: list[dict[str, Any]]) -> None:
    never = runs[2]
    assert [r["steps_to_all"] for r in runs] == [4, 6, None]
    assert median_steps_to_all(runs[:2]) == 5.0
    assert median_steps_to_all([runs[0], never, never]) is None  # more than half never did
    assert median_steps_to_all([runs[0], runs[1], never, never]) is None  # half never did: the median is infinite
    assert median_steps_to_all([runs[0], runs[0], runs[1], never]) == 5.0
    assert median_steps_to_all([]) is None


def test_results_have_a_suites_section_beside_the_unchanged_paper_sections(runs: list[dict[str, Any]]) -> None:
    paper = [_run("paper-1", {3: [2, 3]})]
    suites = {"paper": {"oracle": paper}, "proc-val": {"oracle": runs, "naive": runs[:1]}}
    settings = {"scenes": ["paper-1"], "seeds": [0], "steps": STEPS, "policies": ["oracle"], "n_runs_paper": 1}
    with_suites = aggregate(paper, [], {"oracle": paper}, settings, suites=suites)
    without = aggregate(paper, [], {"oracle": paper}, settings)
    for key in ("layers", "discovery", "illusion", "policies"):
        assert with_suites[key] == without[key], key
    assert without["suites"] == {}
    s = with_suites["suites"]
    assert list(s) == ["paper", "proc-val"] and list(s["proc-val"]) == ["oracle", "naive"]
    assert s["paper"]["oracle"]["discovered"] == 2 and s["paper"]["oracle"]["median_steps_to_all"] == 3.0
    assert s["proc-val"]["naive"] == suite_figures(runs[:1])
    assert set(s["proc-val"]["oracle"]) == {
        "discovered",
        "usable",
        "discovery_rate",
        "false",
        "false_by_kind",
        "median_steps_to_all",
        "audc",
        "persistence",
        "runs",
        "scenes",
    }
    md = markdown(
        with_suites | {"settings": {**settings, "suites": {"proc-val": ["proc-val-0", "proc-val-1", "proc-val-2"]}}},
        "selfdisc eval",
        [],
        rate=4,
    )
    assert "## Suites" in md and "### proc-val (proc-val-0, proc-val-1, proc-val-2)" in md
    assert "| oracle | 5 of 6 | 83.3 % | 5 | 1 / 1 / 1 / 2 | 6 | 0.625 | 3 |" in md
    assert "| naive | 2 of 2 | 100.0 % | 1 | 0 / 0 / 0 / 1 | 4 | 0.750 | 1 |" in md
