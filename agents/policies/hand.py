"""Hand-target actions: the policy says where the hand should go, a fixed controller moves it there.

A learned policy acting directly on six joint velocities spends most of a short training budget
learning to coordinate the arm. The naive motion (``policies/naive.py``) already knows the arm's
kinematics and the table's geometry; this action space gives the learner the same knowledge and leaves
it only the choice the naive motion makes blindly: *where* to move the hand. An action
``a`` in [-1, 1]^4 names a hand-tip target over the objects' area (``x``, ``y``, widened by
``HandTargetConfig.margin`` so the hand can get behind an object), a height (from just above the table,
below every object's top, to lifted) and the hand's roll. Every frame, `hand_target_velocity` moves the
tip towards the target at most ``max_speed`` (a straight line in space) and turns the next waypoint into
joint velocity commands through the arm's hand-down inverse kinematics (``selfdisc_gym.robot``), exactly
as the naive motion turns its waypoints into commands.

`HandTarget` is the `Controller` (``policies/controllers.py``): in training the controller wrapper of
``training/envs.py`` makes the env's action the 4-vector; at evaluation `LearnedPolicy`
(``policies/learned.py``) drives the same controller, so the policy handed to `selfdisc eval` still
outputs the env's six joint velocities. The control period comes from the env (``dt``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces
from selfdisc_gym.agents.policies.controllers import HeldAction

from selfdisc_gym.robot import JOINT_LOWER, JOINT_UPPER, N_JOINTS, VELOCITY_LIMITS, hand_down_ik, hand_tip_fk
from selfdisc_gym.scenes import OBJECT_AREA, TABLE_TOP, table_to_world


@dataclass(frozen=True)
class HandTargetConfig:
    """Ranges of the hand-target action and the controller's speed."""

    margin: float = 0.06  # m, the target area extends the objects' area (scenes.OBJECT_AREA) by this; chosen
    height: tuple[float, float] = (
        0.012,
        0.15,
    )  # m, hand tip above the table: the naive sweep's lowest to lifted; naive.py
    roll: tuple[float, float] = (-1.2, 1.2)  # rad, wrist 3 (the paddle's orientation), as the naive motion's; naive.py
    max_speed: float = 0.4  # m/s, hand tip speed limit (the naive sweeps reach about 0.37 m/s); chosen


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


def hand_target_velocity(joint_pos: np.ndarray, action: np.ndarray, config: HandTargetConfig, dt: float) -> np.ndarray:
    """The env's joint velocity action (float32 (6,), in [-1, 1]) that moves the hand towards the target
    over one control period ``dt`` (s)."""
    return velocity_towards(joint_pos, target_pose(action, config), config.max_speed, dt)


class HandTarget:
    """`Controller` of hand targets: a decision in [-1, 1]^4 is held for ``repeat`` frames, and every frame
    `hand_target_velocity` commands the joints towards it from ``obs["joint_pos"]`` (rad).

    Args:
        dt: the env's control period (s), `controllers.control_period(env)`.
        config: the target's ranges and speed.
        repeat: frames each decision is held.
    """

    def __init__(self, dt: float, config: HandTargetConfig | None = None, repeat: int = 1) -> None:
        if not dt > 0:
            raise ValueError(f"HandTarget: dt must be > 0 s, got {dt}")
        self.dt = float(dt)
        self.config = config or HandTargetConfig()
        self.held = HeldAction(spaces.Box(-1.0, 1.0, (4,), np.float32), repeat)

    @property
    def decision_space(self) -> spaces.Space:
        return self.held.space

    @property
    def repeat(self) -> int:
        return self.held.repeat

    @property
    def done(self) -> bool:
        return self.held.done

    def reset(self, seed: int | None = None) -> None:
        self.held.reset(seed)

    def start(self, decision: Any, obs: Mapping[str, Any]) -> np.ndarray:
        return self.held.start(decision, obs)

    def act(self, obs: Mapping[str, Any]) -> np.ndarray:
        target = self.held.act(obs)
        return hand_target_velocity(np.asarray(obs["joint_pos"]), target, self.config, self.dt)
