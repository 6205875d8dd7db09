"""The model cards (``agents/models/<name>.md``): one per shipped model, in Hugging Face's model-card
format (YAML front matter with a ``model-index``), whose figures are docs/results.json's."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from selfdisc_gym.agents.policies import SHIPPED, shipped_model

#: docs/results.json of the repository (tests/agents/ is two levels below its root)
RESULTS = Path(__file__).resolve().parents[2] / "docs" / "results.json"
SECTIONS = ("## Training Details", "## Evaluation", "## Uses", "## Bias, Risks, and Limitations")


def _card(name: str) -> tuple[dict[str, Any], str]:
    yaml = pytest.importorskip("yaml", reason="PyYAML comes with the [zoo] extra")
    text = Path(shipped_model(name)).with_suffix(".md").read_text(encoding="utf-8")
    assert text.startswith("---\n"), name
    front, body = text.removeprefix("---\n").split("\n---\n", 1)
    return yaml.safe_load(front), body


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_each_shipped_model_has_a_card_with_the_figures_of_results_json(name: str) -> None:
    meta, body = _card(name)
    results = json.loads(RESULTS.read_text())
    assert meta["library_name"] == "stable-baselines3" and meta["license"] == "mit"
    assert f"`{SHIPPED[name]}`" in body and all(section in body for section in SECTIONS)
    training = body.split("## Training Details", 1)[1].split("\n## ", 1)[0]
    assert "    selfdisc train " in training and "**Seed**" in training and "**Data**" in training
    (entry,) = meta["model-index"]
    assert entry["name"] == name
    measured = results["suites"]["proc-test"].get(name)
    if measured is None:  # not in make eval: the card says so, and how to measure it
        assert entry["results"] == [] and name not in results["settings"]["policies"]
        assert "No figures on proc-test" in body and f"--suite proc-test --suite-policy {name}" in body
        return
    (result,) = entry["results"]
    assert result["dataset"] == {"name": "proc-test", "type": "SelfDiscover-v0", "split": "test"}
    metrics = {m["type"]: m["value"] for m in result["metrics"]}
    assert metrics == {
        "discovered": measured["discovered"],
        "discovery_rate": round(measured["discovery_rate"], 3),
        "false_discoveries": measured["false"],
        "median_steps_to_all": measured["median_steps_to_all"],
    }
    assert f"(of {measured['usable']})" in result["metrics"][0]["name"]
    assert f"    {results['settings']['command']}\n" in body  # the command that made them
    for suite, by_policy in results["suites"].items():  # the table: every suite that ran the model
        m = by_policy[name]
        row = (
            f"| {suite} | {m['runs']} | {m['discovered']} | {m['usable']} | {m['false']} | {m['median_steps_to_all']} |"
        )
        assert row in body, row
