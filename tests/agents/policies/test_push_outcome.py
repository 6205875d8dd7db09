"""The push-outcome model: labels from the perception's reading, a logistic ensemble, JSON round trip and checks."""

from __future__ import annotations

import json

import numpy as np
import pytest
from selfdisc_gym.agents.policies.push_outcome import (
    DISPLACED,
    INPUTS,
    NO_READING,
    STAYED,
    LogisticEnsemble,
    OutcomeModel,
    label_push,
)
from selfdisc_gym.agents.policies.slot_features import COLUMN, FEATURES


def test_labels_come_from_the_usability_belief_after_the_push() -> None:
    assert label_push(0.9, 0.1, 0.075) == DISPLACED
    assert label_push(0.05, 0.1, 0.075) == STAYED
    assert label_push(0.1, 0.1, 0.075) == NO_READING
    assert label_push(None, 0.1, 0.075) == NO_READING
    with pytest.raises(ValueError, match="stayed_below"):
        label_push(0.2, 0.1, 0.1)


def test_the_ensemble_learns_a_separable_rule_and_disagrees_less_with_more_data() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(0.0, 0.3, size=(60, 1))
    y = (x[:, 0] > 0.15).astype(float)
    ens = LogisticEnsemble.fresh(members=7, n_inputs=1, l2=0.01)
    ens.fit(x, y, np.random.default_rng(1))
    p, _ = ens.predict(np.array([[0.02], [0.28]]))
    assert p[0] < 0.1 and p[1] > 0.9
    assert ens.predict_members(np.array([[0.28]])).shape == (7, 1)
    # a noisy rule: the members' spread at a point shrinks as the data grow
    x = rng.uniform(0.0, 1.0, size=(400, 1))
    y = (rng.random(400) < 1 / (1 + np.exp(-(6 * x[:, 0] - 3)))).astype(float)
    spread = []
    for n in (10, 400):
        ens = LogisticEnsemble.fresh(members=9, n_inputs=1, l2=0.1)
        ens.fit(x[:n], y[:n], np.random.default_rng(2))
        spread.append(float(ens.predict(np.array([[0.9]]))[1][0]))
    assert spread[0] > 2 * spread[1]


def test_fits_are_reproducible_from_the_seed_and_pulled_towards_the_prior() -> None:
    x = np.array([[0.0], [1.0]])
    y = np.array([0.0, 1.0])
    a, b = LogisticEnsemble.fresh(3, 1), LogisticEnsemble.fresh(3, 1)
    a.fit(x, y, np.random.default_rng(5))
    b.fit(x, y, np.random.default_rng(5))
    assert np.array_equal(a.weights, b.weights)
    strong = LogisticEnsemble(np.zeros((1, 2)), l2=1e6)
    strong.fit(x, y, np.random.default_rng(0))
    assert np.abs(strong.weights).max() < 1e-4  # a strong prior keeps the weights at w0 = 0


def _rows(height: np.ndarray) -> np.ndarray:
    rows = np.zeros((len(height), len(FEATURES)))
    rows[:, COLUMN["valid"]] = 1.0
    rows[:, COLUMN["height"]] = height
    return rows


def test_the_model_learns_from_one_episode_of_pushes_and_resets_to_its_prior() -> None:
    model = OutcomeModel.fresh(members=3, l2=0.01, seed=0)
    before = model.predict(_rows(np.array([0.2])))["p_displaced"][0]
    assert before == pytest.approx(0.5)
    for _ in range(4):  # standing things moved, flat ones stayed
        model.observe(_rows(np.array([0.2]))[0], DISPLACED)
        model.observe(_rows(np.array([0.0]))[0], STAYED)
    model.observe(_rows(np.array([0.1]))[0], NO_READING)
    out = model.predict(_rows(np.array([0.2, 0.0])))
    assert out["p_displaced"][0] > 0.6 > 0.4 > out["p_displaced"][1]
    assert out["p_read"][0] > 0.6  # 8 of 9 pushes were read
    model.reset()
    assert model.predict(_rows(np.array([0.2])))["p_displaced"][0] == pytest.approx(0.5)


def test_save_and_load_round_trip_as_json(tmp_path) -> None:
    model = OutcomeModel.fresh(members=2, seed=0)
    model.fit(_rows(np.array([0.2, 0.0, 0.1])), [DISPLACED, STAYED, NO_READING])
    model.read.settle()
    model.displace.settle()
    path = tmp_path / "model.json"
    model.save(path)
    back = OutcomeModel.load(path)
    assert np.array_equal(back.read.prior, model.read.prior)
    assert np.array_equal(back.displace.weights, model.displace.weights)
    assert json.loads(path.read_text())["inputs"] == list(INPUTS)


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"format": "other"}, "format"),
        ({"inputs": ["height"]}, "inputs"),
        ({"l2": -1.0}, "l2"),
        ({"read": [[0.0] * 3]}, "shape"),
        ({"displace": [["a"] * (len(INPUTS) + 1)]}, "numbers"),
        ({"displace": [[True] * (len(INPUTS) + 1)]}, "numbers"),
        ({"read": []}, "shape"),
    ],
)
def test_a_bad_file_is_refused_naming_the_field(tmp_path, change: dict, match: str) -> None:
    data = {**OutcomeModel.fresh(members=2).to_json(), **change}
    with pytest.raises(ValueError, match=match):
        OutcomeModel.from_json(data)


def test_non_finite_weights_and_extra_keys_are_refused(tmp_path) -> None:
    path = tmp_path / "bad.json"
    data = OutcomeModel.fresh(members=1).to_json()
    path.write_text(json.dumps(data).replace("0.0", "NaN", 1))
    with pytest.raises(ValueError, match="NaN"):
        OutcomeModel.load(path)
    with pytest.raises(ValueError, match="keys"):
        OutcomeModel.from_json({**data, "extra": 1})
