"""SelfPerception on a small synthetic env (no skin: joint velocities are the motion signal)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from selfdisc_gym.wrappers import PerceptionConfig, RewardConfig, SelfPerception

H, W = 120, 160
INFO_KEYS = {
    "self_map",
    "self_map_visual",
    "pixel_self",
    "pixel_self_visual",
    "p_body_moving",
    "p_touch",
    "protoobjects",
    "saliency",
    "usable_map",
}
PROTO_KEYS = {"slot", "id", "mask", "visible", "p_self", "p_usable", "learned_usable", "p_moving", "bbox"}


class BarArmEnv(gym.Env):
    """A bar 'arm' reaching in from the left edge, moved by two joint velocities; one still box."""

    metadata = {"render_modes": []}

    def __init__(self, force_nan: bool = False, image_dtype: Any = np.uint8) -> None:
        self.force_nan = force_nan
        self.image_dtype = image_dtype
        self.action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, (H, W, 3), image_dtype),
                "joint_vel": spaces.Box(-np.inf, np.inf, (2,), np.float32),
                "force": spaces.Box(0.0, np.inf, (8,), np.float32),
            }
        )

    def _obs(self) -> dict[str, np.ndarray]:
        img = np.full((H, W, 3), 100.0)
        img[self.y : self.y + 10, : self.x] = (230, 150, 60)
        img[80:100, 110:130] = (40, 180, 70)
        img = np.clip(img + self.np_random.normal(0, 2.0, img.shape), 0, 255).astype(self.image_dtype)
        force = np.abs(self.np_random.normal(0, 0.02, 8)).astype(np.float32)
        if self.force_nan:
            force[[1, 5]] = np.nan
        vel = (self.vel + self.np_random.normal(0, 0.01, 2)).astype(np.float32)
        return {"image": img, "joint_vel": vel, "force": force}

    def _seg(self) -> np.ndarray:
        seg = np.zeros((H, W), np.int32)
        seg[self.y : self.y + 10, : self.x] = 1
        seg[80:100, 110:130] = 2
        return seg

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.x, self.y = 60, 30
        self.vel = np.zeros(2)
        return self._obs(), {"seg": self._seg()}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1, 1)
        self.vel = 2.0 * a
        self.x = int(np.clip(self.x + round(self.vel[0]), 20, 100))
        self.y = int(np.clip(self.y + round(self.vel[1]), 5, 60))
        return self._obs(), 1.0, False, False, {"seg": self._seg()}


SENSORS = {"image": "image", "motion": "joint_vel", "force": "force"}


def _actions(n: int) -> list[np.ndarray]:
    """Move for 40 steps, pause 20, repeat: a naive non-goal-directed motion."""
    acts = []
    for k in range(n):
        if (k // 20) % 3 == 2:
            acts.append(np.zeros(2, np.float32))
        else:
            acts.append(np.array([np.sin(k / 6.0), np.cos(k / 9.0)], np.float32))
    return acts


def _run(env: gym.Env, n: int, seed: int = 0) -> list[tuple[dict, float, dict]]:
    out = []
    obs, info = env.reset(seed=seed)
    out.append((obs, 0.0, info))
    for a in _actions(n):
        obs, r, _, _, info = env.step(a)
        out.append((obs, float(r), info))
    return out


@pytest.fixture(scope="module")
def episode() -> list[tuple[dict, float, dict]]:
    return _run(SelfPerception(BarArmEnv(), sensors=SENSORS), 240)


def test_observation_space_has_the_contract_keys_and_observations_fit(episode) -> None:
    env = SelfPerception(BarArmEnv(), sensors=SENSORS)
    sp = env.observation_space
    assert sp["self_map"].shape == (1, 24, 32) and sp["objects"].shape == (6, 8)
    assert sp["body_moving"].shape == (1,) and sp["touching"].shape == (1,)
    assert "image" in sp.spaces and "joint_vel" in sp.spaces
    for obs, _, _ in episode[::40]:
        assert sp.contains(obs), {k: (v.dtype, v.shape) for k, v in obs.items()}


def test_info_perception_carries_the_contract_keys(episode) -> None:
    _, _, info = episode[-1]
    p = info["perception"]
    assert INFO_KEYS <= set(p)
    assert p["self_map"].shape == (24, 32) and p["self_map_visual"].shape == (24, 32)
    for key in ("pixel_self", "pixel_self_visual", "saliency", "usable_map"):
        assert p[key].shape == (H, W) and p[key].dtype == np.float32
        assert 0.0 <= p[key].min() and p[key].max() <= 1.0
    want = np.zeros((H, W), np.float32)  # the usable map: the highest learned P(usable) over visible masks,
    for po in p["protoobjects"]:  # none on what reads self
        want[po["mask"]] = np.maximum(want[po["mask"]], po["learned_usable"])
        assert po["learned_usable"] == po["p_usable"] or po["p_usable"] == pytest.approx(0.1)
    want[p["pixel_self"] > 0.5] = 0.0
    np.testing.assert_array_equal(p["usable_map"], want)
    assert isinstance(p["p_body_moving"], float) and isinstance(p["p_touch"], float)
    assert len(p["protoobjects"]) >= 1
    for po in p["protoobjects"]:
        assert set(po) == PROTO_KEYS
        assert po["mask"].shape == (H, W) and po["mask"].dtype == bool and len(po["bbox"]) == 4
    # every step, remembered-but-unseen slots included: masks have the image's shape; unseen ones are empty
    for _, _, step_info in episode:
        for po in step_info["perception"]["protoobjects"]:
            assert po["mask"].shape == (H, W), po
            assert po["visible"] or not po["mask"].any()
    ids = [po["id"] for po in p["protoobjects"]]
    assert len(ids) == len(set(ids))
    assert np.isfinite(info["intrinsic_reward"])


def test_returned_reward_is_env_reward_plus_weighted_intrinsic() -> None:
    env = SelfPerception(BarArmEnv(), sensors=SENSORS, intrinsic_weight=0.5)
    env.reset(seed=0)
    seen_nonzero = False
    for a in _actions(60):
        _, r, _, _, info = env.step(a)
        assert r == pytest.approx(1.0 + 0.5 * info["intrinsic_reward"])
        seen_nonzero |= info["intrinsic_reward"] > 0
    assert seen_nonzero


def test_reward_terms_can_be_switched_off() -> None:
    cfg = PerceptionConfig(
        reward=RewardConfig(
            use_self_info=False, use_usable_info=False, use_certain_bonus=False, use_touch_novelty=False
        )
    )
    env = SelfPerception(BarArmEnv(), sensors=SENSORS, config=cfg)
    env.reset(seed=0)
    for a in _actions(30):
        _, r, _, _, info = env.step(a)
        assert info["intrinsic_reward"] == 0.0 and r == 1.0


def test_same_seed_gives_the_same_perception_bit_for_bit(episode) -> None:
    again = _run(SelfPerception(BarArmEnv(), sensors=SENSORS), 240)
    for (o1, r1, i1), (o2, r2, i2) in zip(episode, again, strict=True):
        for key in ("self_map", "objects", "body_moving", "touching"):
            np.testing.assert_array_equal(o1[key], o2[key])
        assert r1 == r2
        np.testing.assert_array_equal(i1["perception"]["pixel_self"], i2["perception"]["pixel_self"])


def test_reset_forgets_the_beliefs(episode) -> None:
    env = SelfPerception(BarArmEnv(), sensors=SENSORS)
    fresh, _ = env.reset(seed=3)
    for a in _actions(100):
        env.step(a)
    again, info = env.reset(seed=3)
    for key in ("self_map", "objects", "body_moving", "touching"):
        np.testing.assert_array_equal(fresh[key], again[key])
    assert info["intrinsic_reward"] == 0.0


def test_self_map_finds_the_moving_bar_far_better_than_chance(episode) -> None:
    """IoU of pixel_self > 0.6 with the true arm over the steps 100-240 (the bar covers ~4% of the
    image, so a chance-level map scores about 0.04); measured 0.6-0.7."""
    ious = []
    for _, _, info in episode[100:]:
        true = info["seg"] == 1
        pred = info["perception"]["pixel_self"] > 0.6
        ious.append((true & pred).sum() / max((true | pred).sum(), 1))
    assert np.mean(ious) > 0.4, np.mean(ious)
    vis = [
        ((i["seg"] == 1) & (i["perception"]["pixel_self_visual"] > 0.6)).sum()
        / max(((i["seg"] == 1) | (i["perception"]["pixel_self_visual"] > 0.6)).sum(), 1)
        for _, _, i in episode[100:]
    ]
    assert np.mean(vis) > 0.3, np.mean(vis)


def test_still_box_is_out_and_not_usable(episode) -> None:
    _, _, info = episode[-1]
    box = [po for po in info["perception"]["protoobjects"] if po["mask"][85:95, 115:125].mean() > 0.5]
    assert len(box) == 1 and box[0]["p_self"] < 0.2 and box[0]["p_usable"] < 0.5


def test_nan_force_cells_do_not_poison_the_beliefs() -> None:
    clean = _run(SelfPerception(BarArmEnv(), sensors=SENSORS), 60)
    with pytest.warns(RuntimeWarning, match="'force' gave non-finite values") as caught:
        nan = _run(SelfPerception(BarArmEnv(force_nan=True), sensors=SENSORS), 60)
    assert len(caught) == 1  # warned once, not on each of the 61 observations
    for (o1, _, _), (o2, _, _) in zip(clean, nan, strict=True):
        assert np.isfinite(o2["touching"]).all() and np.isfinite(o2["self_map"]).all()
        np.testing.assert_allclose(o1["touching"], o2["touching"], atol=1e-6)
        np.testing.assert_array_equal(o1["self_map"], o2["self_map"])


def test_nan_motion_channel_is_ignored() -> None:
    env = SelfPerception(BarArmEnv(), sensors={"image": "image", "motion": lambda o: np.r_[o["joint_vel"], np.nan]})
    with pytest.warns(RuntimeWarning, match="'motion' gave non-finite values"):
        obs, _ = env.reset(seed=0)
    moving = []
    for k, a in enumerate(_actions(40)):
        obs, *_ = env.step(a)
        assert np.isfinite(obs["body_moving"]).all() and np.isfinite(obs["self_map"]).all()
        if k >= 25:
            moving.append(obs["body_moving"][0])
    assert np.mean(moving) > 0.5


def test_missing_key_is_rejected_at_construction_naming_it() -> None:
    with pytest.raises(ValueError, match="'accel'.*not a key"):
        SelfPerception(BarArmEnv())  # default sensors want SelfDiscover keys
    with pytest.raises(ValueError, match="'proximity'"):
        SelfPerception(BarArmEnv(), sensors={**SENSORS, "proximity": "proximity"})


def test_image_that_is_not_hxwx3_uint8_is_rejected() -> None:
    with pytest.raises(ValueError, match="image.*uint8"):
        SelfPerception(BarArmEnv(image_dtype=np.float32), sensors=SENSORS)
    with pytest.raises(ValueError, match="image.*HxWx3"):
        SelfPerception(BarArmEnv(), sensors={**SENSORS, "image": "joint_vel"})


def test_non_dict_observation_and_unknown_sensor_are_rejected() -> None:
    with pytest.raises(ValueError, match="Dict observation"):
        SelfPerception(gym.make("CartPole-v1"))
    with pytest.raises(ValueError, match="unknown sensors"):
        SelfPerception(BarArmEnv(), sensors={**SENSORS, "sonar": "image"})


@pytest.mark.parametrize(("height", "width"), [(0, 0), (1, 1), (4, 40), (5, 200)])
def test_an_image_too_small_for_the_perception_is_refused_by_name(height: int, width: int) -> None:
    env = BarArmEnv()
    wide = env.observation_space
    assert isinstance(wide, spaces.Dict)
    env.observation_space = spaces.Dict({**wide.spaces, "image": spaces.Box(0, 255, (height, width, 3), np.uint8)})
    with pytest.raises(ValueError, match=rf"sensor 'image' of {width}x{height} pixels is smaller than the perception"):
        SelfPerception(env, sensors=SENSORS)
