"""Property-based tests (hypothesis): invalid specs always name their field; suite scenes always pass their checks."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from selfdisc_gym import procedural, scene_checks
from selfdisc_gym.scene_geometry import footprint_gap
from selfdisc_gym.scenes import SHAPES, TABLE_HALF, scene_specs, suite_names, validate_scene, validate_spec

SIZE_RANGE = (0.005, 0.15)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
not_a_number = st.one_of(
    st.text(max_size=5), st.booleans(), st.none(), st.just(float("nan")), st.just(float("inf")), st.just(-float("inf")),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2), st.lists(st.floats(0, 1), min_size=1, max_size=2),
)  # fmt: skip
not_a_list = st.one_of(
    st.text(max_size=5), st.booleans(), st.none(), st.dictionaries(st.text(max_size=3), st.integers())
)


@st.composite
def valid_specs(draw: st.DrawFn) -> dict[str, Any]:
    shape = draw(st.sampled_from(sorted(SHAPES)))
    kind = draw(st.sampled_from(["movable", "fixed", "sticker"]))
    spec: dict[str, Any] = {
        "shape": shape,
        "kind": kind,
        "size": draw(st.lists(st.floats(*SIZE_RANGE), min_size=SHAPES[shape], max_size=SHAPES[shape])),
        "rgba": draw(st.lists(st.floats(0, 1), min_size=4, max_size=4)),
        "xy": [draw(st.floats(-TABLE_HALF[0], TABLE_HALF[0])), draw(st.floats(-TABLE_HALF[1], TABLE_HALF[1]))],
    }
    if draw(st.booleans()):
        spec["yaw"] = draw(st.floats(-100, 100))
    if kind == "movable" and draw(st.booleans()):
        spec["mass"] = draw(st.floats(0.001, 5.0))
    if draw(st.booleans()):
        spec["name"] = draw(
            st.text(st.characters(categories=["L", "N", "Zs"]), min_size=1, max_size=80).filter(str.isprintable)
        )
    return spec


def _bad_numbers(n: int, lo: float, hi: float) -> st.SearchStrategy[Any]:
    """Values that are not n numbers in [lo, hi]: wrong types, wrong counts, a bad element, out of range."""
    good = st.floats(lo, hi)
    wrong_count = st.integers(0, 6).filter(lambda k: k != n).flatmap(lambda k: st.lists(good, min_size=k, max_size=k))
    one_bad = st.tuples(st.lists(good, min_size=n, max_size=n), st.integers(0, n - 1), not_a_number).map(
        lambda t: [*t[0][: t[1]], t[2], *t[0][t[1] + 1 :]]
    )
    out_of_range = st.tuples(
        st.lists(good, min_size=n, max_size=n), st.integers(0, n - 1), st.sampled_from([-1, 1])
    ).map(lambda t: [*t[0][: t[1]], (hi + 1e-3 + abs(hi)) if t[2] > 0 else (lo - 1e-3 - abs(lo)), *t[0][t[1] + 1 :]])
    return st.one_of(not_a_list, wrong_count, one_bad, out_of_range)


def _bad_scalar(lo: float, hi: float, lo_included: bool = True) -> st.SearchStrategy[Any]:
    """Values that are not one number in [lo, hi] (or (lo, hi] without ``lo_included``)."""
    below = st.floats(max_value=lo, exclude_max=lo_included, allow_nan=False)
    above = st.floats(min_value=hi, exclude_min=True, allow_nan=False)
    return st.one_of(not_a_number, below, above)


BAD = {
    "shape": st.one_of(st.text(max_size=8).filter(lambda s: s not in SHAPES), not_a_list, st.lists(st.sampled_from(sorted(SHAPES)), min_size=1), st.integers()),
    "kind": st.one_of(st.text(max_size=8).filter(lambda s: s not in ("movable", "fixed", "sticker")), not_a_list, st.lists(st.just("movable"), min_size=1)),
    "rgba": _bad_numbers(4, 0.0, 1.0),
    "yaw": _bad_scalar(-100.0, 100.0),
    "name": st.one_of(st.integers(), st.none(), st.just(""), st.lists(st.text(max_size=3)), st.text(min_size=81, max_size=90),
                      st.text(max_size=5).map(lambda s: s + "\n")),
}  # fmt: skip


@given(spec=valid_specs(), data=st.data())
@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_a_spec_with_one_bad_field_raises_value_error_naming_it(spec: dict[str, Any], data: st.DataObject) -> None:
    validate_spec(spec)  # the base spec is valid
    field = data.draw(st.sampled_from(["shape", "kind", "size", "rgba", "xy", "mass", "yaw", "name"]))
    if field == "size":
        value = data.draw(_bad_numbers(SHAPES[spec["shape"]], *SIZE_RANGE))
    elif field == "xy":
        value = data.draw(_bad_numbers(2, -TABLE_HALF[0], TABLE_HALF[0]))
    elif field == "mass":
        value = data.draw(
            st.floats(0.01, 5.0) if spec["kind"] != "movable" else _bad_scalar(0.0, 5.0, lo_included=False)
        )
    else:
        value = data.draw(BAD[field])
    with pytest.raises(ValueError) as err:
        validate_scene([{**spec, field: value}])
    assert f"object 0: {field!r}" in str(err.value), (field, value, str(err.value))


@given(spec=valid_specs())
@settings(max_examples=200, deadline=None)
def test_a_valid_spec_validates_and_round_trips(spec: dict[str, Any]) -> None:
    checked = validate_spec(spec)
    assert validate_spec(checked.to_dict()) == checked
    assert checked.shape == spec["shape"] and checked.kind == spec["kind"]


# ---------------------------------------------------------------- procedural seeds
@given(seed=st.integers(0, 2**63 - 1))
@example(seed=3740963)  # a box 13 mm from a truck on the separating axis, yet circles apart: not a problem
@settings(max_examples=40, deadline=None)
def test_any_seed_gives_a_valid_apart_visible_reachable_scene(seed: int) -> None:
    specs = procedural.generate(seed)
    assert procedural.generate(seed) == specs  # a pure function of the seed
    checked = validate_scene(specs)
    assert 2 <= len(checked) <= 5 and any(s.kind == "movable" for s in checked)
    assert scene_checks.layout_problems(specs) == []
    bodies = [scene_checks.Body(s) for s in checked]
    for i, a in enumerate(bodies):
        for b in bodies[i + 1 :]:
            gap = footprint_gap(a.outline, b.outline)
            same_chain = a.chain is not None and a.chain == b.chain
            need = -0.002 if same_chain else scene_checks.GAP - 1e-9
            # footprint_gap is the separating-axis gap, a lower bound of the true distance: two objects whose
            # circumscribed circles are `need` apart are apart however their axes lie
            circles_apart = math.dist(a.spec.xy, b.spec.xy) >= a.radius + b.radius + need
            assert gap >= need or circles_apart, (seed, a.spec.name, b.spec.name, gap)


@given(name=st.sampled_from(suite_names("proc-train") + suite_names("proc-val") + suite_names("proc-test")))
@settings(max_examples=40, deadline=None)
def test_any_suite_name_gives_a_scene_that_passes_its_checks(name: str) -> None:
    specs = scene_specs(name)
    assert scene_checks.layout_problems(specs) == []


@pytest.mark.slow
def test_no_two_names_across_the_splits_give_the_same_layout() -> None:
    layouts: dict[str, str] = {}
    for split in ("proc-train", "proc-val", "proc-test"):
        for name in suite_names(split):
            key = json.dumps(sorted((s["shape"], s["kind"], tuple(s["xy"])) for s in scene_specs(name)))
            assert key not in layouts, (name, layouts.get(key))
            layouts[key] = name
    assert len(layouts) == 1200
