"""Property-based tests (hypothesis) of SelfDiscover-v0's constructor arguments and actions."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import selfdisc_gym.env as env_module
from selfdisc_gym.env import SelfDiscoverEnv

NOISE_LIMITS = {
    "accel_noise": 16 * 9.81,
    "force_noise": 200.0,
    "proximity_noise": 1.0,
    "image_noise": 255.0,
    "light_variation": 1.0,
}
_not_numbers: st.SearchStrategy[Any] = st.one_of(
    st.none(), st.booleans(), st.text(max_size=5), st.lists(st.floats(), max_size=2), st.just({})
)
_non_finite = st.sampled_from([math.nan, math.inf, -math.inf])


def _bad_noise(limit: float) -> st.SearchStrategy[Any]:
    return st.one_of(
        _non_finite,
        st.floats(max_value=-1e-12, allow_nan=False, allow_infinity=False),
        st.floats(min_value=limit * (1 + 1e-9) + 1e-12, allow_nan=False, allow_infinity=False),
        _not_numbers,
    )


BAD_VALUES: dict[str, st.SearchStrategy[Any]] = {
    **{name: _bad_noise(limit) for name, limit in NOISE_LIMITS.items()},
    "control_hz": st.one_of(
        _non_finite,
        st.floats(max_value=0.999, allow_nan=False),
        st.floats(min_value=240.001, allow_nan=False),
        st.text(max_size=4),
        st.booleans(),
        st.none(),
    ),
    "substeps": st.one_of(
        st.integers(max_value=0),
        st.integers(min_value=101),
        st.floats(),  # any float, even 4.0: an integer is expected
        st.booleans(),
        st.text(max_size=3),
    ),
    "image_size": st.one_of(
        st.tuples(st.integers(max_value=15), st.integers(16, 1024)),
        st.tuples(st.integers(16, 1024), st.integers(min_value=1025)),
        st.tuples(st.floats(), st.floats()),
        st.lists(st.integers(16, 1024), min_size=0, max_size=1),
        st.lists(st.integers(16, 1024), min_size=3, max_size=4),
        st.text(max_size=8),
        st.none(),
        st.integers(),
    ),
    "render_mode": st.one_of(
        st.text(max_size=10).filter(lambda s: s not in ("rgb_array", "human")), st.integers(), st.booleans()
    ),
    "scene": st.one_of(st.integers(), st.floats(), st.none(), st.dictionaries(st.text(max_size=3), st.integers())),
}


def _refuse(*args: object, **kwargs: object) -> None:
    raise AssertionError("pybullet was touched before the arguments were checked")


@settings(max_examples=300, deadline=None)
@given(data=st.data(), name=st.sampled_from(sorted(BAD_VALUES)))
def test_any_invalid_constructor_argument_raises_naming_it(data: st.DataObject, name: str) -> None:
    value = data.draw(BAD_VALUES[name], label=name)
    with mock.patch.object(env_module, "World", _refuse), pytest.raises((ValueError, TypeError)) as caught:
        SelfDiscoverEnv(**{name: value})
    assert str(caught.value).startswith(name), str(caught.value)


_valid_args = st.fixed_dictionaries(
    {
        **{name: st.floats(0.0, limit) for name, limit in NOISE_LIMITS.items()},
        "control_hz": st.floats(1.0, 240.0),
        "image_size": st.tuples(st.integers(16, 48), st.integers(16, 48)),
        "scene": st.sampled_from(["paper-1", "paper-9", "illusion", "random"]),
    }
)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(args=_valid_args, extra=st.integers(0, 20), seed=st.integers(0, 2**31))
def test_any_valid_arguments_build_an_env_whose_observations_stay_in_its_space(
    args: dict[str, Any], extra: int, seed: int
) -> None:
    substeps = min(100, math.ceil(60.0 / args["control_hz"]) + extra)  # physics rate >= 60 Hz
    env = SelfDiscoverEnv(substeps=substeps, **args)
    try:
        assert env.metadata["render_fps"] == args["control_hz"]
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        rng = np.random.default_rng(seed)
        for _ in range(3):
            obs, *_ = env.step(rng.uniform(-1.0, 1.0, 6))
            assert env.observation_space.contains(obs)
    finally:
        env.close()


@pytest.fixture(scope="module")
def env() -> Iterator[SelfDiscoverEnv]:
    e = SelfDiscoverEnv(scene="paper-9")
    yield e
    e.close()


_finite = st.floats(allow_nan=False, allow_infinity=False)
_bad_actions = st.one_of(
    # wrong shape
    st.lists(_finite, max_size=5).map(np.array),
    st.lists(_finite, min_size=7, max_size=9).map(np.array),
    st.lists(_finite, min_size=12, max_size=12).map(lambda v: np.array(v).reshape(2, 6)),
    st.just(np.float32(0.5)),
    # six values, one of them not finite
    st.tuples(st.lists(_finite, min_size=5, max_size=5), _non_finite, st.integers(0, 5)).map(
        lambda t: np.insert(np.array(t[0]), t[2], t[1])
    ),
    # not numbers
    st.text(max_size=6),
    st.none(),
    st.just({"shoulder_pan": 0.1}),
    st.just([0.0, 0.0, "x", 0.0, 0.0, 0.0]),
)


@settings(max_examples=150, deadline=None)
@given(action=_bad_actions)
def test_any_invalid_action_raises_value_error_naming_the_action(env: SelfDiscoverEnv, action: Any) -> None:
    if env.robot is None:
        env.reset(seed=0)
    before = env.robot.joint_state()[0] if env.robot is not None else None
    with pytest.raises(ValueError, match="^action"):
        env.step(action)
    assert env.robot is not None and before is not None
    assert np.array_equal(env.robot.joint_state()[0], before)  # no step was taken


_valid_actions = st.lists(
    st.lists(st.floats(-1e6, 1e6, allow_nan=False, width=32), min_size=6, max_size=6), min_size=1, max_size=6
)


@settings(max_examples=25, deadline=None)
@given(actions=_valid_actions, seed=st.integers(0, 1000), as_list=st.booleans())
def test_any_finite_actions_keep_observations_in_the_observation_space(
    env: SelfDiscoverEnv, actions: list[list[float]], seed: int, as_list: bool
) -> None:
    obs, _ = env.reset(seed=seed)
    assert env.observation_space.contains(obs)
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a if as_list else np.array(a, np.float32))
        assert env.observation_space.contains(obs), {k: (v.min(), v.max()) for k, v in obs.items()}
        assert reward == 0.0 and terminated is False and truncated is False
        assert info["seg"].shape == obs["image"].shape[:2]
