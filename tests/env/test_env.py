"""SelfDiscover-v0: the gymnasium contract, determinism, bad input, pickling, memory, vector envs."""

from __future__ import annotations

import pickle
import warnings
from collections.abc import Iterator
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import selfdisc_gym  # noqa: F401  (registers the env)
from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.scenes import SCENE_NAMES

OBS_KEYS = {"image", "accel", "force", "proximity", "joint_pos", "joint_vel", "ee_uv", "arm_uv"}


@pytest.fixture(scope="module")
def env() -> Iterator[SelfDiscoverEnv]:
    e = SelfDiscoverEnv()
    yield e
    e.close()


def _rollout(env: SelfDiscoverEnv, seed: int, actions: np.ndarray) -> list[dict[str, np.ndarray]]:
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, *_ = env.step(a)
        out.append(obs)
    return out


def test_spaces_keys_shapes_and_types(env: SelfDiscoverEnv) -> None:
    obs, info = env.reset(seed=0)
    assert set(obs) == OBS_KEYS
    assert env.action_space == gym.spaces.Box(-1.0, 1.0, (6,), np.float32)
    assert obs["image"].shape == (120, 160, 3) and obs["image"].dtype == np.uint8
    n = env.n_cells
    assert n >= 24
    assert obs["accel"].shape == (n, 3) and obs["force"].shape == (n,) and obs["proximity"].shape == (n,)
    assert obs["joint_pos"].shape == (6,) and obs["joint_vel"].shape == (6,) and obs["ee_uv"].shape == (2,)
    assert env.observation_space.contains(obs)
    assert info["seg"].shape == (120, 160) and info["seg"].dtype == np.int32
    assert {"label", "name", "kind", "usable"} <= set(info["objects"][0])
    assert isinstance(info["arm_moving"], bool) and isinstance(info["touching"], list)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert type(reward) is float and reward == 0.0
    assert type(terminated) is bool and type(truncated) is bool
    assert env.observation_space.contains(obs)


def test_metadata_is_copied_per_instance_and_image_size_is_honoured() -> None:
    e = SelfDiscoverEnv(image_size=(96, 64), render_mode="rgb_array")
    try:
        assert SelfDiscoverEnv.metadata == {"render_modes": ["rgb_array", "human"], "render_fps": 30}
        assert e.metadata is not SelfDiscoverEnv.metadata
        obs, info = e.reset(seed=1)
        assert obs["image"].shape == (64, 96, 3) and info["seg"].shape == (64, 96)
        frame = e.render()
        assert frame is not None and frame.shape == (64, 96, 3) and np.array_equal(frame, obs["image"])
        assert not np.shares_memory(frame, obs["image"])
    finally:
        e.close()
        e.close()  # twice is safe


def test_gymnasium_check_env_passes_without_warnings(env: SelfDiscoverEnv) -> None:
    from gymnasium.utils.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    assert [str(w.message) for w in caught] == []


def test_sb3_check_env_passes_with_only_the_named_shape_warnings(env: SelfDiscoverEnv) -> None:
    from stable_baselines3.common.env_checker import check_env

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    # The accepted warnings: the contract fixes accel as (n_cells, 3) and arm_uv as (4, 2); SB3 prefers
    # 1-D vectors. Policies flatten them (MultiInputPolicy's Flatten extractor does so already).
    assert len(messages) == 2, messages
    assert all("unconventional shape" in m for m in messages), messages
    assert {"accel", "arm_uv"} == {m.split()[2] for m in messages}, messages


def test_same_seed_and_actions_give_bit_identical_observations_for_100_steps() -> None:
    actions = np.random.default_rng(7).uniform(-1, 1, (100, 6)).astype(np.float32)
    a, b = SelfDiscoverEnv(), SelfDiscoverEnv()
    try:
        ra, rb = _rollout(a, 11, actions), _rollout(b, 11, actions)
    finally:
        a.close()
        b.close()
    for t, (oa, ob) in enumerate(zip(ra, rb, strict=True)):
        for k in OBS_KEYS:
            assert np.array_equal(oa[k], ob[k]), (t, k)
    # and the episode did something: the arm moved and the camera saw it
    assert not np.array_equal(ra[0]["joint_pos"], ra[-1]["joint_pos"])
    assert not np.array_equal(ra[0]["image"], ra[-1]["image"])


def test_reset_with_seed_then_reset_without_is_reproducible_and_seeds_differ(env: SelfDiscoverEnv) -> None:
    first = [env.reset(seed=5)[0], env.reset()[0]]
    again = [env.reset(seed=5)[0], env.reset()[0]]
    for x, y in zip(first, again, strict=True):
        for k in OBS_KEYS:
            assert np.array_equal(x[k], y[k]), k
    # the second reset continues the generator: a different start (joint jitter, image noise)
    assert not np.array_equal(first[0]["joint_pos"], first[1]["joint_pos"])
    other = env.reset(seed=6)[0]
    assert np.abs(other["joint_pos"] - first[0]["joint_pos"]).max() > 1e-3


def test_consecutive_observations_and_infos_share_no_memory(env: SelfDiscoverEnv) -> None:
    o1, i1 = env.reset(seed=0)
    o2, _, _, _, i2 = env.step(np.zeros(6, np.float32))
    o3, _, _, _, i3 = env.step(np.zeros(6, np.float32))
    for k in OBS_KEYS:
        assert not np.shares_memory(o1[k], o2[k]) and not np.shares_memory(o2[k], o3[k]), k
    assert not np.shares_memory(i2["seg"], i3["seg"])
    assert i2["objects"] is not i3["objects"] and i2["objects"][0] is not i3["objects"][0]


def test_bad_actions_raise_value_error(env: SelfDiscoverEnv) -> None:
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, 0, np.nan, 0, 0, 0], np.float32))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([0, 0, 0, np.inf, 0, 0], np.float32))
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        env.step(np.zeros(5, np.float32))
    with pytest.raises(ValueError, match=r"shape \(6,\)"):
        env.step(np.zeros((2, 6), np.float32))
    with pytest.raises(ValueError, match="action"):
        env.step("fast")
    # the rejected actions never reached the simulator: the state is still finite and usable
    obs, *_ = env.step(np.zeros(6, np.float32))
    assert np.all(np.isfinite(obs["joint_pos"]))


def test_out_of_range_actions_are_clipped_to_the_unit_box() -> None:
    big = np.array([5.0, -3.0, 2.0, -7.0, 1.5, -1.2], np.float32)
    a, b = SelfDiscoverEnv(), SelfDiscoverEnv()
    try:
        a.reset(seed=3)
        b.reset(seed=3)
        for _ in range(5):
            oa, *_ = a.step(big)
            ob, *_ = b.step(np.clip(big, -1, 1))
    finally:
        a.close()
        b.close()
    for k in OBS_KEYS:
        assert np.array_equal(oa[k], ob[k]), k


def test_unknown_scene_lists_the_known_ones(env: SelfDiscoverEnv) -> None:
    with pytest.raises(ValueError) as err:
        env.reset(options={"scene": "paper-11"})
    for name in SCENE_NAMES:
        assert name in str(err.value)
    with pytest.raises(ValueError, match="paper-1"):
        SelfDiscoverEnv(scene="kitchen")
    with pytest.raises(ValueError, match="option"):
        env.reset(options={"scenery": "paper-1"})


GOOD = {"shape": "box", "size": [0.03, 0.03, 0.03], "rgba": [1, 0, 0, 1], "xy": [0.0, 0.0], "kind": "movable"}


def test_scene_specs_build_and_label_objects_in_order(env: SelfDiscoverEnv) -> None:
    specs = [
        {**GOOD, "name": "a"},
        {**GOOD, "shape": "cylinder", "size": [0.03, 0.08], "xy": [0.05, -0.1], "kind": "fixed", "name": "b"},
        {**GOOD, "shape": "sphere", "size": [0.03], "xy": [-0.05, 0.12], "mass": 0.05, "yaw": 0.4},
    ]
    _, info = env.reset(seed=0, options={"scene": specs})
    got = [(o["label"], o["name"], o["kind"], o["usable"]) for o in info["objects"]]
    assert got[:2] == [(2, "a", "movable", True), (3, "b", "fixed", False)]
    assert got[2][0] == 4 and got[2][2:] == ("movable", True)
    # the chosen scene stays for the next reset without options
    _, info = env.reset(seed=0)
    assert [o["name"] for o in info["objects"]][:2] == ["a", "b"]
    env.reset(seed=0, options={"scene": "paper-1"})


def test_paper_scenes_hold_thirteen_movable_objects_and_a_chain(env: SelfDiscoverEnv) -> None:
    movable = 0
    for k in range(1, 11):
        _, info = env.reset(seed=0, options={"scene": f"paper-{k}"})
        movable += sum(o["kind"] == "movable" for o in info["objects"])
        visible = set(np.unique(info["seg"]).tolist())
        for o in info["objects"]:
            assert o["label"] in visible, (k, o["name"])  # every object is in the camera's view
    assert movable == 13
    _, info = env.reset(seed=0, options={"scene": "paper-8"})
    a, b = (np.array(o["xyz"]) for o in info["objects"])
    assert np.linalg.norm(a - b) < 0.07  # two 6 cm boxes side by side: pushing one pushes the other
    env.reset(seed=0, options={"scene": "paper-1"})


def test_random_scene_draws_one_to_five_objects_from_the_seed(env: SelfDiscoverEnv) -> None:
    counts, names = [], []
    for seed in range(8):
        _, info = env.reset(seed=seed, options={"scene": "random"})
        counts.append(len(info["objects"]))
        names.append([o["name"] for o in info["objects"]])
    assert min(counts) >= 1 and max(counts) <= 5 and len(set(counts)) > 1
    _, info = env.reset(seed=3, options={"scene": "random"})
    assert [o["name"] for o in info["objects"]] == names[3]
    env.reset(seed=0, options={"scene": "paper-1"})


def test_pickled_env_is_independent_of_the_original() -> None:
    original = SelfDiscoverEnv(scene="paper-2")
    try:
        original.reset(seed=4)
        ref = SelfDiscoverEnv(scene="paper-2")
        ref.reset(seed=4)
        copy = pickle.loads(pickle.dumps(original))
        assert copy.world.client is not original.world.client
        copy.reset(seed=9)
        for _ in range(20):
            copy.step(np.ones(6, np.float32))
        o_orig, *_ = original.step(np.zeros(6, np.float32))
        o_ref, *_ = ref.step(np.zeros(6, np.float32))
        for k in OBS_KEYS:
            assert np.array_equal(o_orig[k], o_ref[k]), k
        copy.close()
        o_orig, *_ = original.step(np.zeros(6, np.float32))  # closing the copy leaves the original alive
        assert np.all(np.isfinite(o_orig["joint_pos"]))
        ref.close()
    finally:
        original.close()


def _rss_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    import os

    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.skipif(not __import__("os").path.exists("/proc/self/statm"), reason="needs /proc (Linux)")
def test_200_resets_grow_memory_by_less_than_50_mb(env: SelfDiscoverEnv) -> None:
    for i in range(10):
        env.reset(seed=i, options={"scene": f"paper-{i % 10 + 1}"})
    before = _rss_mb()
    for i in range(200):
        env.reset(seed=i, options={"scene": "random" if i % 2 else f"paper-{i % 10 + 1}"})
    grown = _rss_mb() - before
    env.reset(seed=0, options={"scene": "paper-1"})
    assert grown < 50.0, f"{grown:.1f} MB"


def test_subproc_vec_env_with_two_workers_runs_the_registered_id() -> None:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    def make() -> gym.Env:
        return gym.make("selfdisc_gym:SelfDiscover-v0")

    venv = SubprocVecEnv([make, make], start_method="spawn")
    try:
        venv.seed(0)
        obs: Any = venv.reset()  # a dict of arrays (VecEnvObs is the union of every kind)
        assert obs["image"].shape == (2, 120, 160, 3) and obs["accel"].shape[0] == 2
        for _ in range(3):
            obs, rewards, dones, infos = venv.step(np.zeros((2, 6), np.float32))
        assert rewards.tolist() == [0.0, 0.0] and len(infos) == 2 and "seg" in infos[0]
        # SB3 seeds worker i with seed + i: two different starts (the home pose is jittered per seed)
        assert np.abs(obs["joint_pos"][0] - obs["joint_pos"][1]).max() > 1e-3
    finally:
        venv.close()


def test_human_render_mode_without_a_display_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    with pytest.raises(ValueError, match="display"):
        SelfDiscoverEnv(render_mode="human")
    with pytest.raises(ValueError, match="render_mode"):
        SelfDiscoverEnv(render_mode="video")
