"""Constructor and reset arguments of SelfDiscover-v0 are checked before pybullet is touched."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from typing import Any, cast

import numpy as np
import pytest

import selfdisc_gym.env as env_module
from selfdisc_gym.env import SelfDiscoverEnv

NAN, INF = math.nan, math.inf


@pytest.fixture
def no_pybullet(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fail the test if the env gets as far as building its pybullet world."""

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("pybullet was touched before the arguments were checked")

    monkeypatch.setattr(env_module, "World", refuse)


BAD_ARGUMENTS = [
    # (argument, value, exception, a fragment of the message besides the argument's name)
    ("accel_noise", NAN, ValueError, "finite"),
    ("accel_noise", -0.1, ValueError, "[0,"),
    ("accel_noise", 1e3, ValueError, "full scale"),
    ("accel_noise", "0.05", TypeError, "real number"),
    ("force_noise", NAN, ValueError, "finite"),
    ("force_noise", INF, ValueError, "finite"),
    ("force_noise", 500.0, ValueError, "full scale"),
    ("proximity_noise", -1e-9, ValueError, "[0, 1]"),
    ("proximity_noise", 2.0, ValueError, "[0, 1]"),
    ("image_noise", NAN, ValueError, "finite"),
    ("image_noise", 300.0, ValueError, "pixel range"),
    ("image_noise", None, TypeError, "real number"),
    ("light_variation", NAN, ValueError, "finite"),
    ("light_variation", -0.5, ValueError, "[0, 1]"),
    ("light_variation", 5.0, ValueError, "[0, 1]"),
    ("control_hz", NAN, ValueError, "finite"),
    ("control_hz", INF, ValueError, "finite"),
    ("control_hz", 1e-3, ValueError, "[1, 240]"),
    ("control_hz", 1e4, ValueError, "[1, 240]"),
    ("control_hz", "30", TypeError, "real number"),
    ("control_hz", True, TypeError, "real number"),
    ("substeps", 2.7, TypeError, "integer"),
    ("substeps", 4.0, TypeError, "integer"),
    ("substeps", 0, ValueError, "[1, 100]"),
    ("substeps", 10**6, ValueError, "[1, 100]"),
    ("substeps", False, TypeError, "integer"),
    ("image_size", (10**6, 10**6), ValueError, "[16, 1024]"),
    ("image_size", (8, 8), ValueError, "[16, 1024]"),
    ("image_size", (160.0, 120.0), TypeError, "two integers"),
    ("image_size", (160,), TypeError, "two integers"),
    ("image_size", "160x120", TypeError, "two integers"),
    ("image_size", None, TypeError, "two integers"),
    ("render_mode", "video", ValueError, "rgb_array"),
    ("render_mode", 1, TypeError, "rgb_array"),
    ("scene", 7, TypeError, "scene name"),
    ("scene", {"shape": "box"}, TypeError, "scene name"),
    ("depth", 1, TypeError, "True or False"),
    ("depth", "yes", TypeError, "True or False"),
]


@pytest.mark.parametrize(("name", "value", "error", "fragment"), BAD_ARGUMENTS)
def test_bad_constructor_argument_names_itself_before_pybullet(
    no_pybullet: None, name: str, value: object, error: type, fragment: str
) -> None:
    with pytest.raises(error) as caught:
        SelfDiscoverEnv(**{name: cast(Any, value)})  # wrong kinds on purpose
    message = str(caught.value)
    assert message.startswith(name), message
    assert fragment in message, message
    assert repr(value)[:20] in message or str(value) in message, message


def test_substeps_of_a_million_is_refused_at_once(no_pybullet: None) -> None:
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="substeps"):
        SelfDiscoverEnv(substeps=10**6)
    assert time.perf_counter() - t0 < 1.0


def test_physics_rate_below_60_hz_is_refused_with_the_substeps_needed(no_pybullet: None) -> None:
    with pytest.raises(ValueError, match=r"control_hz \* substeps.*at least 6\b"):
        SelfDiscoverEnv(control_hz=10.0, substeps=4)


def test_unknown_scene_name_is_refused_before_pybullet(no_pybullet: None) -> None:
    with pytest.raises(ValueError, match="unknown scene 'paper-11'"):
        SelfDiscoverEnv(scene="paper-11")


def test_valid_numbers_of_other_types_are_accepted_and_canonicalised() -> None:
    e = SelfDiscoverEnv(
        image_size=cast(Any, np.array([64, 48])),  # numpy numbers on purpose
        control_hz=cast(Any, np.float32(20.0)),
        substeps=cast(Any, np.int64(6)),
        accel_noise=np.float64(0.0),
        force_noise=0,
        light_variation=1,
    )
    try:
        assert (e.camera_config.width, e.camera_config.height) == (64, 48)
        assert type(e.physics.control_hz) is float and e.physics.control_hz == 20.0
        assert type(e.physics.substeps) is int and e.physics.substeps == 6
        assert type(e.skin_config.force_noise) is float
        obs, _ = e.reset(seed=0)
        assert obs["image"].shape == (48, 64, 3) and e.observation_space.contains(obs)
    finally:
        e.close()


def test_bounds_themselves_are_accepted() -> None:
    e = SelfDiscoverEnv(image_size=(16, 16), control_hz=240.0, substeps=1, proximity_noise=1.0, image_noise=255.0)
    try:
        obs, _ = e.reset(seed=0)
        assert e.observation_space.contains(obs)
    finally:
        e.close()


@pytest.fixture(scope="module")
def env() -> Iterator[SelfDiscoverEnv]:
    e = SelfDiscoverEnv()
    yield e
    e.close()


@pytest.mark.parametrize(
    ("options", "error", "pattern"),
    [
        ("x", TypeError, "options must be None or a dict"),
        (["scene"], TypeError, "options must be None or a dict"),
        ({"scne": "paper-1"}, ValueError, r"unknown reset option\(s\) \['scne'\]"),
        ({"scene": 3}, TypeError, r"options\['scene'\] must be a scene name"),
        ({"scene": "nope"}, ValueError, "unknown scene 'nope'"),
        ({"scene": [{"shape": "cone"}]}, ValueError, "object 0"),
    ],
)
def test_bad_reset_options_raise_and_leave_the_env_as_it_was(
    env: SelfDiscoverEnv, options: object, error: type, pattern: str
) -> None:
    env.reset(seed=3, options={"scene": "paper-2"})
    state = env.np_random.bit_generator.state
    with pytest.raises(error, match=pattern):
        env.reset(seed=99, options=options)  # type: ignore[arg-type]
    assert env.np_random.bit_generator.state == state  # the refused reset did not reseed
    obs, _ = env.step(np.zeros(6, np.float32))[:2]
    assert env.observation_space.contains(obs)
    again, info = env.reset()
    assert [o["name"] for o in info["objects"]] == [o["name"] for o in env._objects_info]
    assert env._scene == "paper-2"


@pytest.mark.parametrize(("seed", "error"), [(-1, ValueError), (1.5, TypeError), ("0", TypeError), (True, TypeError)])
def test_bad_seed_names_the_seed(env: SelfDiscoverEnv, seed: object, error: type) -> None:
    with pytest.raises(error, match="seed must be None or a non-negative integer"):
        env.reset(seed=seed)  # type: ignore[arg-type]


def test_numpy_integer_seed_equals_the_python_int(env: SelfDiscoverEnv) -> None:
    a, _ = env.reset(seed=cast(Any, np.int64(7)))  # a numpy integer on purpose
    b, _ = env.reset(seed=7)
    assert all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize(
    "action",
    [["0.5"] * 6, np.full(6, 0.5 + 1j), [True] * 6, np.array([object()] * 6), "000000"],
    ids=["text", "complex", "bool", "objects", "string"],
)
def test_an_action_of_anything_but_real_numbers_is_refused(env: SelfDiscoverEnv, action: object) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be an array of 6 real numbers"):
        env.step(action)


def test_reset_and_step_after_close_are_clear_errors() -> None:
    e = SelfDiscoverEnv()
    e.reset(seed=0)
    e.close()
    with pytest.raises(RuntimeError, match=r"reset\(\) after close\(\): this env is closed"):
        e.reset(seed=0)
    with pytest.raises(RuntimeError, match=r"step\(\) after close\(\): this env is closed"):
        e.step(np.zeros(6, np.float32))


def test_an_object_the_physics_loses_ends_the_episode_naming_scene_and_object(
    env: SelfDiscoverEnv, monkeypatch: pytest.MonkeyPatch
) -> None:
    """5e-324 kg is refused by the spec check; let it through to see the guard behind it."""
    import selfdisc_gym.scenes as scenes
    import selfdisc_gym.specs as vocabulary

    monkeypatch.setattr(vocabulary, "_MIN_MASS", 0.0)
    specs = [dict(s) for s in scenes.scene_specs("paper-1")]
    specs[0]["mass"] = 5e-324
    env.reset(seed=0, options={"scene": specs})
    with pytest.raises(ValueError, match=r"scene of the given object specs: object 0 \('red box'.*left the simulation"):
        env.step(np.zeros(6, np.float32))
    with pytest.raises(RuntimeError, match=r"call reset\(\) before step\(\)"):  # the episode has ended
        env.step(np.zeros(6, np.float32))
    env.reset(seed=0, options={"scene": "paper-1"})
