"""Hand-target actions: the target's ranges and the controller's speed limit."""

from __future__ import annotations

import numpy as np
import pytest

#: the registered env's control period (30 Hz)
DT = 1.0 / 30.0


def test_hand_target_action_maps_corners_to_the_widened_object_area() -> None:
    from selfdisc_gym.agents.policies.hand import HandTargetConfig, target_pose

    from selfdisc_gym.scenes import OBJECT_AREA, TABLE_TOP, table_to_world

    c = HandTargetConfig()
    low = target_pose(np.array([-1, -1, -1, -1]), c)
    high = target_pose(np.array([1, 1, 1, 1]), c)
    assert np.allclose(low[:2], table_to_world((OBJECT_AREA[0][0] - c.margin, OBJECT_AREA[1][0] - c.margin)))
    assert np.allclose(high[:2], table_to_world((OBJECT_AREA[0][1] + c.margin, OBJECT_AREA[1][1] + c.margin)))
    assert np.allclose([low[2], high[2]], [TABLE_TOP + c.height[0], TABLE_TOP + c.height[1]])
    assert np.allclose([low[3], high[3]], c.roll)
    assert np.allclose(target_pose(np.array([5, 5, 5, 5]), c), high)  # clipped
    with pytest.raises(ValueError, match="4 values"):
        target_pose(np.zeros(6), c)


def test_hand_target_velocity_moves_the_tip_towards_the_target_at_the_speed_limit() -> None:
    from selfdisc_gym.agents.policies.hand import HandTargetConfig, hand_target_velocity, target_pose

    from selfdisc_gym.robot import HOME, VELOCITY_LIMITS, hand_tip_fk

    c = HandTargetConfig()
    action = np.array([0.5, 0.0, -1.0, 0.0])  # far from the home pose: down on the table
    q = HOME.copy()
    goal = target_pose(action, c)[:3]
    before = np.linalg.norm(hand_tip_fk(q) - goal)
    for _ in range(5):
        v = hand_target_velocity(q, action, c, DT)
        assert v.shape == (6,) and v.dtype == np.float32 and np.all(np.abs(v) <= 1)
        q = q + v * VELOCITY_LIMITS * DT  # what the env's velocity control does, ideally
    moved = before - np.linalg.norm(hand_tip_fk(q) - goal)
    assert 0.6 * 5 * c.max_speed * DT < moved <= 1.01 * 5 * c.max_speed * DT
