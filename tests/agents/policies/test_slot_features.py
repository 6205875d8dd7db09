"""Per-slot features from the perception (`slot_features`): each on a synthetic input whose answer is known."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.agents.policies.slot_features import COLUMN, FEATURES, plane_inverse_depth, slot_features

H, W, K = 60, 80, 4
GREY = (128, 128, 128)


def _scene() -> dict:
    """A grey table with a red 10 x 10 block at (20..30, 20..30) and a grey print at (50..60, 20..30)."""
    image = np.full((H, W, 3), GREY, np.uint8)
    image[20:30, 20:30] = (200, 30, 30)
    objects = np.zeros((K, 8), np.float32)
    objects[0] = [1, 25 / W, 25 / H, 10 / W, 10 / H, 0.1, 0.1, 0.0]
    objects[1] = [1, 55 / W, 25 / H, 10 / W, 10 / H, 0.2, 0.3, 0.4]
    return {
        "objects": objects,
        "ids": np.array([5, 2, -1, -1]),
        "image": image,
        "saliency": np.array([2.0, 1.0, 0.0, 0.0]),
        "area_px": np.array([100.0, 50.0, 0.0, 0.0]),
        "unseen_frames": np.array([0, 4, 0, 0]),
        "max_unseen": 8,
    }


def _f(table: np.ndarray, slot: int, name: str) -> float:
    return float(table[slot, COLUMN[name]])


def test_every_feature_is_bounded_and_an_empty_slot_reads_zero() -> None:
    table = slot_features(**_scene())
    assert table.shape == (K, len(FEATURES))
    assert (table >= 0).all() and (table <= 1).all()
    assert not table[2:].any()


def test_ranks_saliency_fill_shape_unseen_pushed_and_the_table_columns() -> None:
    table = slot_features(**_scene(), pushes={2: 5, 5: 1})
    assert _f(table, 0, "saliency") == 1.0 and _f(table, 1, "saliency") == 0.5
    assert _f(table, 0, "saliency_rank") == 1.0 and _f(table, 1, "saliency_rank") == 0.0
    # id 2 was attended before id 5
    assert _f(table, 1, "attention_rank") == 1.0 and _f(table, 0, "attention_rank") == 0.0
    assert _f(table, 0, "fill") == pytest.approx(1.0) and _f(table, 1, "fill") == pytest.approx(0.5)
    assert _f(table, 0, "squareness") == pytest.approx(1.0)
    assert _f(table, 1, "unseen") == pytest.approx(0.5)
    assert _f(table, 1, "pushed") == 1.0 and _f(table, 0, "pushed") == pytest.approx(1 / 3)
    assert _f(table, 1, "p_usable") == pytest.approx(0.3) and _f(table, 1, "p_moving") == pytest.approx(0.4)
    assert _f(table, 0, "area") == pytest.approx(100 / (W * H))


def test_contrast_is_high_on_the_red_block_and_zero_on_a_print_of_the_table_colour() -> None:
    table = slot_features(**_scene())
    assert _f(table, 0, "contrast") > 0.5
    assert _f(table, 1, "contrast") == pytest.approx(0.0, abs=1e-4)


def test_height_is_the_share_of_the_camera_height_and_zero_on_the_plane_or_without_depth() -> None:
    scene = _scene()
    plane = np.full((H, W), 1 / 2.0)  # the table 2 m away along every ray
    depth = np.full((H, W), 2.0)
    depth[20:30, 20:30] = 1.5  # the block's top at 1 - 1.5 / 2 = 0.25 of the camera's height
    table = slot_features(**scene, depth=depth, plane_inv_depth=plane)
    assert _f(table, 0, "height") == pytest.approx(0.25)
    assert _f(table, 1, "height") == pytest.approx(0.0)
    assert _f(slot_features(**scene), 0, "height") == 0.0


def test_neighbours_count_touching_boxes_and_hand_distance_is_over_the_diagonal() -> None:
    scene = _scene()
    far = slot_features(**scene, ee_uv=np.array([25.0, 25.0]))
    assert _f(far, 0, "neighbours") == 0.0
    assert _f(far, 0, "hand_distance") == pytest.approx(0.0, abs=1e-6)
    assert _f(far, 1, "hand_distance") == pytest.approx(30 / np.hypot(W, H))
    scene["objects"][1, 1] = 34 / W  # the print's box now starts at x = 29: it meets the block's
    near = slot_features(**scene)
    assert _f(near, 0, "neighbours") == pytest.approx(1 / 3) and _f(near, 1, "neighbours") == pytest.approx(1 / 3)


def test_plane_inverse_depth_evaluates_the_working_coefficients_at_full_pixel_centres() -> None:
    # 1/z = 0.01 u + 0.5 in working pixels at half the resolution: full pixel x=3 is working u = 1.25
    plane = plane_inverse_depth(np.array([0.01, 0.0, 0.5]), (4, 8), (2, 4))
    assert plane.shape == (4, 8)
    assert plane[0, 3] == pytest.approx(0.01 * 1.25 + 0.5)


def test_bad_inputs_name_the_field() -> None:
    scene = _scene()
    with pytest.raises(ValueError, match="saliency"):
        slot_features(**{**scene, "saliency": np.zeros(3)})
    with pytest.raises(ValueError, match="image"):
        slot_features(**{**scene, "image": scene["image"].astype(np.float32)})
    with pytest.raises(ValueError, match="depth"):
        slot_features(**scene, depth=np.ones((2, 2)), plane_inv_depth=np.ones((H, W)))
    with pytest.raises(ValueError, match="max_unseen"):
        slot_features(**{**scene, "max_unseen": 0})


def test_the_perception_slots_of_the_real_env_are_bounded_and_something_stands() -> None:
    import gymnasium as gym
    from selfdisc_gym.agents.policies.controllers import perception_ids
    from selfdisc_gym.agents.policies.slot_features import PerceptionSlots
    from selfdisc_gym.wrappers import SelfPerception

    env = SelfPerception(gym.make("selfdisc_gym:SelfDiscover-v0", max_episode_steps=100, depth=True))
    try:
        slots = PerceptionSlots(env, perception_ids(env))
        obs, _ = env.reset(seed=0, options={"scene": "proc-val-3"})
        for _ in range(30):
            obs, *_ = env.step(np.zeros(6, np.float32))
        table = slots(obs)
        assert table.shape == (obs["objects"].shape[0], len(FEATURES))
        assert (table >= 0).all() and (table <= 1).all()
        valid = table[:, COLUMN["valid"]] > 0
        assert valid.any() and (table[valid, COLUMN["height"]] > 0.01).any()  # an object stands on the table
    finally:
        env.close()
