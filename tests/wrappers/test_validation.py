"""Every config field is checked (validation.py): property-based tests with hypothesis.

Random invalid values of any one field always raise ValueError naming the class and the field; random
valid configs (every field drawn from what its rule accepts, the ordered pairs put in order) construct.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, cast

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from selfdisc_gym.wrappers import (
    AttentionConfig,
    MotionConfig,
    PerceptionConfig,
    ProtoobjectConfig,
    RewardConfig,
    TopDownConfig,
    TouchConfig,
    UsabilityConfig,
    VisualFieldConfig,
)
from selfdisc_gym.wrappers.validation import Custom, Flag, Int, Real, Rule

CONFIGS = [
    MotionConfig,
    TouchConfig,
    AttentionConfig,
    VisualFieldConfig,
    TopDownConfig,
    ProtoobjectConfig,
    UsabilityConfig,
    RewardConfig,
]
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
JUNK = st.one_of(st.none(), st.text(max_size=3), st.just(object()), st.lists(st.integers(), max_size=2))


def _valid_custom(name: str) -> st.SearchStrategy[Any]:
    unit = st.floats(0.0, 1.0)
    if name == "p_a":
        raw = st.lists(st.floats(0.01, 1.0), min_size=5, max_size=5)
        return raw.map(lambda xs: tuple(x / sum(xs) for x in xs))
    if name == "reference_colours":
        rgb = st.tuples(*[st.integers(0, 255)] * 3)
        return st.lists(rgb, max_size=3).map(tuple)
    if name == "line_start":
        return st.tuples(unit, unit)
    if name == "certain_thresholds":
        return st.lists(st.floats(0.0, 1.0, exclude_min=True, exclude_max=True), max_size=3).map(tuple)
    raise AssertionError(f"no strategy for custom field {name}")


def _invalid_custom(name: str) -> st.SearchStrategy[Any]:
    bad_number = st.sampled_from([math.nan, math.inf, -1.0, 2.0])
    if name == "p_a":
        return st.one_of(
            JUNK,
            st.just((0.2,) * 4),
            st.just((0.5, 0.5, 0.1, 0.1, 0.1)),
            st.just((0.0, 0.25, 0.25, 0.25, 0.25)),
            bad_number.map(lambda x: (x, 0.25, 0.25, 0.25, 0.25)),
        )
    if name == "reference_colours":
        return st.one_of(
            st.none(),
            st.text(min_size=1, max_size=3),
            st.just(((1, 2),)),
            st.just(((0, 0, 256),)),
            st.just(((0.5, 0, 0),)),
        )
    if name == "line_start":
        return st.one_of(JUNK, st.just((0.5,)), bad_number.map(lambda x: (x, 0.5)))
    if name == "certain_thresholds":
        return st.one_of(st.none(), st.just(0.5), st.just((0.0,)), bad_number.map(lambda x: (0.5, x)))
    raise AssertionError(f"no strategy for custom field {name}")


def valid(name: str, rule: Rule) -> st.SearchStrategy[Any]:
    if isinstance(rule, Flag):
        return st.booleans()
    if isinstance(rule, Int):
        return st.integers(rule.lo, rule.hi)
    if isinstance(rule, Real):
        lo = rule.lo if math.isfinite(rule.lo) else -1e6
        hi = rule.hi if math.isfinite(rule.hi) else 1e6
        return st.floats(
            lo,
            hi,
            exclude_min=rule.lo_open and math.isfinite(rule.lo),
            exclude_max=rule.hi_open and math.isfinite(rule.hi),
        )
    assert isinstance(rule, Custom)
    return _valid_custom(name)


def invalid(name: str, rule: Rule) -> st.SearchStrategy[Any]:
    if isinstance(rule, Flag):
        return st.one_of(JUNK, st.integers(), st.floats())
    if isinstance(rule, Int):
        outside = [st.integers(max_value=rule.lo - 1), st.integers(min_value=rule.hi + 1)]
        return st.one_of(JUNK, st.booleans(), st.floats(), *outside)
    if isinstance(rule, Real):
        bad = [JUNK, st.booleans(), st.just(math.nan)]
        if math.isfinite(rule.lo):
            bad.append(st.floats(max_value=rule.lo, exclude_max=not rule.lo_open, allow_nan=False))
        elif rule.lo_open:
            bad.append(st.just(-math.inf))
        if math.isfinite(rule.hi):
            bad.append(st.floats(min_value=rule.hi, exclude_min=not rule.hi_open, allow_nan=False))
        elif rule.hi_open:
            bad.append(st.just(math.inf))
        return st.one_of(*bad)
    assert isinstance(rule, Custom)
    return _invalid_custom(name)


def test_every_field_of_every_config_has_a_rule_and_the_defaults_pass() -> None:
    for cls in CONFIGS:
        assert sorted(cls.RULES) == sorted(f.name for f in dataclasses.fields(cls)), cls
        cls()


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
@SETTINGS
@given(data=st.data())
def test_an_invalid_value_of_any_field_raises_naming_the_field(cls: Any, data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(sorted(cls.RULES)), label="field")
    value = data.draw(invalid(name, cls.RULES[name]), label="value")
    with pytest.raises(ValueError, match=rf"^{cls.__name__}\.{name} must be .*, got "):
        cls(**{name: value})


def _put_in_order(cls: Any, kw: dict[str, Any]) -> None:
    order = getattr(cls, "ORDER", ())
    for _ in range(len(order) + 1):  # chains (p_min <= prior <= p_max) settle in a few passes
        for low, high, _ in order:
            if kw[low] > kw[high]:
                kw[low], kw[high] = kw[high], kw[low]
    for low, high, strict in order:
        assume(kw[low] < kw[high] if strict else kw[low] <= kw[high])


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
@SETTINGS
@given(data=st.data())
def test_random_valid_configs_construct(cls: Any, data: st.DataObject) -> None:
    kw = {name: data.draw(valid(name, rule), label=name) for name, rule in sorted(cls.RULES.items())}
    _put_in_order(cls, kw)
    if cls is AttentionConfig:
        # the uint8 colour labels: hue bins (twice with the offset bins), the background class, value bins
        if 2 * kw["hue_bins"] + 1 > 254:
            kw["offset_hue_bins"] = False
        labels = 2 * kw["hue_bins"] + 1 if kw["offset_hue_bins"] else kw["hue_bins"]
        kw["value_bins"] = min(kw["value_bins"], 255 - labels)
    config = cls(**kw)
    assert all(getattr(config, k) == v for k, v in kw.items())


def test_ordered_fields_and_colour_bins_name_both_fields() -> None:
    with pytest.raises(ValueError, match="p_min <= p_max.*p_min=0.6, p_max=0.5"):
        MotionConfig(p_min=0.6, p_max=0.5)
    with pytest.raises(ValueError, match="p_min <= prior"):
        UsabilityConfig(prior=0.01)
    with pytest.raises(ValueError, match="force_low < force_high"):
        TouchConfig(force_low=1.5)
    with pytest.raises(ValueError, match="hue_bins \\+ value_bins <= 255.*hue_bins=180, value_bins=100"):
        AttentionConfig(hue_bins=180, value_bins=100, offset_hue_bins=False)
    AttentionConfig(hue_bins=180, value_bins=75, offset_hue_bins=False)  # the largest that fits
    with pytest.raises(ValueError, match="2 \\* hue_bins \\+ value_bins \\+ 1 <= 255.*hue_bins=100, value_bins=55"):
        AttentionConfig(hue_bins=100, value_bins=55)  # the offset bins take another 100 labels
    AttentionConfig(hue_bins=100, value_bins=54)


def test_the_issue_examples_are_rejected_with_the_field_and_value() -> None:
    with pytest.raises(ValueError, match=r"MotionConfig\.p_switch must be a number in \[0, 1\], got 2\.0"):
        MotionConfig(p_switch=2.0)
    with pytest.raises(ValueError, match=r"VisualFieldConfig\.l_move_body_moving_self .* got nan"):
        VisualFieldConfig(l_move_body_moving_self=math.nan)
    with pytest.raises(ValueError, match=r"RewardConfig\.w_self_info must be a finite number, got inf"):
        RewardConfig(w_self_info=math.inf)
    with pytest.raises(ValueError, match=r"AttentionConfig\.hue_bins must be an integer in \[1, 180\], got 1000"):
        AttentionConfig(hue_bins=1000)
    with pytest.raises(ValueError, match=r"MotionConfig\.window must be an integer .*, got 6\.0"):
        MotionConfig(window=6.0)


def test_perception_config_takes_only_its_layers_configs() -> None:
    with pytest.raises(ValueError, match="PerceptionConfig.motion must be a MotionConfig"):
        PerceptionConfig(motion=cast(Any, TouchConfig()))  # the wrong layer's config, on purpose
    with pytest.raises(ValueError, match="PerceptionConfig.reward must be a RewardConfig"):
        PerceptionConfig(reward=cast(Any, {"w_self_info": 1.0}))  # a dict, on purpose
