"""Hand-target actions: the policy says where the hand should go, a fixed controller moves it there.

A learned policy acting directly on six joint velocities spends most of a short training budget
learning to coordinate the arm. The naive motion (``agents/naive.py``) already knows the arm's
kinematics and the table's geometry; this action space gives the learner the same knowledge and leaves
it only the choice the naive motion makes blindly: *where* to move the hand. An action
``a`` in [-1, 1]^4 names a hand-tip target over the objects' area (``x``, ``y``, widened by
``HandTargetConfig.margin`` so the hand can get behind an object), a height (from just above the table,
below every object's top, to lifted) and the hand's roll. Every frame, `hand_target_velocity` moves the
tip towards the target at most ``max_speed`` (a straight line in space) and turns the next waypoint into
joint velocity commands through the arm's hand-down inverse kinematics (``selfdisc_gym.robot``), exactly
as the naive motion turns its waypoints into commands.

`HandTargetAction` is the training-side wrapper (the env's action becomes the 4-vector);
`selfdisc_gym.agents.training.train.LearnedPolicy` applies the same controller at evaluation time, so the
policy handed to `selfdisc eval` still outputs the env's six joint velocities.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from selfdisc_gym.robot import JOINT_LOWER, JOINT_UPPER, N_JOINTS, VELOCITY_LIMITS, hand_down_ik, hand_tip_fk
from selfdisc_gym.scenes import OBJECT_AREA, TABLE_TOP, table_to_world


@dataclass(frozen=True)
class HandTargetConfig:
    """Ranges of the hand-target action and the controller's speed."""

    margin: float = 0.06  # m, the target area extends the objects' area (scenes.OBJECT_AREA) by this; chosen
    height: tuple[float, float] = (0.012, 0.15)  # m, hand tip above the table: the naive sweep's lowest to lifted; naive.py
    roll: tuple[float, float] = (-1.2, 1.2)  # rad, wrist 3 (the paddle's orientation), as the naive motion's; naive.py
    max_speed: float = 0.4  # m/s, hand tip speed limit (the naive sweeps reach about 0.37 m/s); chosen
    dt: float = 1.0 / 30.0  # s, the env's control period


def target_pose(action: np.ndarray, config: HandTargetConfig) -> np.ndarray:
    """(x, y, z, roll) in the world frame for an action in [-1, 1]^4 (clipped)."""
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1), -1.0, 1.0)
    if a.shape != (4,):
        raise ValueError(f"hand-target action must have 4 values (x, y, height, roll), got shape {a.shape}")
    s = (a + 1.0) / 2.0
    (x0, x1), (y0, y1) = OBJECT_AREA
    m = config.margin
    tx = x0 - m + s[0] * (x1 - x0 + 2 * m)
    ty = y0 - m + s[1] * (y1 - y0 + 2 * m)
    wx, wy = table_to_world((tx, ty))
    z = TABLE_TOP + config.height[0] + s[2] * (config.height[1] - config.height[0])
    roll = config.roll[0] + s[3] * (config.roll[1] - config.roll[0])
    return np.array([wx, wy, z, roll])


def velocity_towards(joint_pos: np.ndarray, goal: np.ndarray, max_speed: float, dt: float) -> np.ndarray:
    """The env's joint velocity action (float32 (6,), in [-1, 1]) that moves the hand's tip one control
    period towards ``goal`` = (x, y, z, roll) (world, m and rad): a straight line at most ``max_speed``
    (m/s), the next waypoint turned into joint targets by the hand-down inverse kinematics."""
    q = np.asarray(joint_pos, dtype=np.float64).reshape(-1)
    if q.shape != (N_JOINTS,):
        raise ValueError(f"joint_pos must have {N_JOINTS} values, got shape {q.shape}")
    tip = hand_tip_fk(q)
    step = goal[:3] - tip
    dist = float(np.linalg.norm(step))
    reach = max_speed * dt
    waypoint = goal[:3] if dist <= reach else tip + step * (reach / dist)
    # roll (wrist 3) turns at most its velocity limit per frame, as any joint command does
    q_next = hand_down_ik(waypoint[0], waypoint[1], waypoint[2], roll=goal[3])
    q_next[4] = 0.0  # wrist 2 straight, as hand_down_ik assumes
    q_next = np.clip(q_next, JOINT_LOWER, JOINT_UPPER)
    return np.clip((q_next - q) / dt / VELOCITY_LIMITS, -1.0, 1.0).astype(np.float32)


def hand_target_velocity(joint_pos: np.ndarray, action: np.ndarray, config: HandTargetConfig) -> np.ndarray:
    """The env's joint velocity action (float32 (6,), in [-1, 1]) that moves the hand towards the target."""
    return velocity_towards(joint_pos, target_pose(action, config), config.max_speed, config.dt)


class HandTargetAction(gym.Wrapper):
    """Make the action a hand target in [-1, 1]^4; each step commands the joints towards it.

    The wrapped env's observation must hold ``joint_pos`` (rad, as SelfDiscover-v0's).
    """

    def __init__(self, env: gym.Env, config: HandTargetConfig | None = None) -> None:
        super().__init__(env)
        obs_space = env.observation_space
        if not isinstance(obs_space, spaces.Dict) or "joint_pos" not in obs_space.spaces:
            raise ValueError("HandTargetAction: the observation must be a Dict with 'joint_pos' (rad)")
        self.config = config or HandTargetConfig()
        self.action_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self._q: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._q = np.asarray(obs["joint_pos"], dtype=np.float64).copy()
        return obs, info

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        if self._q is None:
            raise ValueError("HandTargetAction: step() before reset()")
        obs, reward, terminated, truncated, info = self.env.step(hand_target_velocity(self._q, action, self.config))
        self._q = np.asarray(obs["joint_pos"], dtype=np.float64).copy()
        return obs, reward, terminated, truncated, info
