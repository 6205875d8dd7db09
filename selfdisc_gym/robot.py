"""The robot: a humanoid torso with a left arm of six revolute joints (``assets/humanoid_left_arm.urdf``).

UR5-like proportions: shoulder pan (about z) and shoulder lift (about y) at the shoulder, a 0.4 m upper
arm, the elbow (about y), a 0.4 m forearm, a spherical wrist (wrist 1 about y, wrist 2 about z, wrist 3
about the hand's axis) and a 0.14 m paddle hand whose tip is the end effector. With all joints at zero the
arm points straight ahead (+x). Velocity control: an action in [-1, 1] per joint is scaled by the joint's
velocity limit; commands that would cross a joint limit within one control step are cut at the limit.

The module also holds the arm's planar inverse kinematics for a hand pointing straight down
(:func:`hand_down_ik`), which the naive motion uses to sweep over the table; it is numpy only.
"""

from __future__ import annotations

from importlib import resources
from typing import Any

import numpy as np

#: URDF file name inside ``selfdisc_gym/assets``.
URDF_NAME = "humanoid_left_arm.urdf"
#: The six controlled joints, base to hand.
JOINT_NAMES = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
N_JOINTS = len(JOINT_NAMES)
#: Joint limits (rad), as in the URDF.
JOINT_LOWER = np.array([-1.6, -0.5, -2.7, -0.5, -1.2, -2.0])
JOINT_UPPER = np.array([1.2, 2.0, 0.2, 2.8, 1.2, 2.0])
#: Velocity limits (rad/s), as in the URDF; an action of 1 commands this speed.
VELOCITY_LIMITS = np.array([1.5, 1.5, 2.0, 2.5, 2.5, 2.5])
#: Motor force limits (N m), as in the URDF.
EFFORT_LIMITS = np.array([60.0, 60.0, 40.0, 10.0, 10.0, 10.0])
#: Shoulder (pan and lift axes) in the robot base frame = world frame (m).
SHOULDER = np.array([0.02, 0.25, 1.15])
UPPER_ARM_LENGTH = 0.40  # m, shoulder to elbow
FOREARM_LENGTH = 0.40  # m, elbow to wrist centre
HAND_LENGTH = 0.14  # m, wrist centre to the hand's tip (the end effector)
#: Link names carrying skin (upper arm, forearm, hand), see ``skin.py``.
SKIN_LINKS = ("upper_arm", "forearm", "hand")
#: The arm's chain as the observation ``arm_uv`` gives it: the skin links' frames (at the shoulder-lift,
#: elbow and wrist-3 joints) and the hand's tip.
ARM_POINTS = ("shoulder", "elbow", "wrist", "tip")


def urdf_path() -> str:
    """Absolute path of the robot's URDF (package data)."""
    return str(resources.files("selfdisc_gym").joinpath("assets", URDF_NAME))


def hand_down_ik(x: float, y: float, z: float, roll: float = 0.0) -> np.ndarray:
    """Joint angles that put the hand's tip at world (x, y, z) with the hand pointing straight down.

    Pan turns the arm's vertical plane towards (x, y); shoulder lift and elbow solve the planar two-link
    problem for the wrist centre with the elbow below the shoulder-wrist line (a humanoid's elbow:
    upper arm hanging forward, forearm rising to the wrist; lift > 0 lowers the arm, elbow < 0 raises
    the forearm back); wrist 1 makes the hand vertical; wrist 3 is ``roll``.
    Targets outside the reach are pulled onto its boundary.
    """
    dx, dy = x - SHOULDER[0], y - SHOULDER[1]
    pan = float(np.arctan2(dy, dx))
    horiz = float(np.hypot(dx, dy))
    drop = SHOULDER[2] - (z + HAND_LENGTH)  # wrist centre below the shoulder (m)
    l1, l2 = UPPER_ARM_LENGTH, FOREARM_LENGTH
    dist = float(np.clip(np.hypot(horiz, drop), abs(l1 - l2) + 1e-3, l1 + l2 - 1e-3))
    cos_elbow = (dist**2 - l1**2 - l2**2) / (2 * l1 * l2)
    bend = float(np.arccos(np.clip(cos_elbow, -1.0, 1.0)))
    lift = float(np.arctan2(drop, horiz) + np.arctan2(l2 * np.sin(bend), l1 + l2 * np.cos(bend)))
    elbow = -bend
    wrist_1 = np.pi / 2 - lift - elbow
    q = np.array([pan, lift, elbow, wrist_1, 0.0, roll])
    return np.clip(q, JOINT_LOWER, JOINT_UPPER)


def hand_tip_fk(q: np.ndarray) -> np.ndarray:
    """World position of the hand's tip from the joint angles (wrist 2 taken as zero)."""
    pan, lift, elbow, wrist_1 = (float(v) for v in q[:4])
    a1, a2, a3 = lift, lift + elbow, lift + elbow + wrist_1  # pitch below the horizontal
    horiz = UPPER_ARM_LENGTH * np.cos(a1) + FOREARM_LENGTH * np.cos(a2) + HAND_LENGTH * np.cos(a3)
    drop = UPPER_ARM_LENGTH * np.sin(a1) + FOREARM_LENGTH * np.sin(a2) + HAND_LENGTH * np.sin(a3)
    return np.array([SHOULDER[0] + horiz * np.cos(pan), SHOULDER[1] + horiz * np.sin(pan), SHOULDER[2] - drop])


#: A resting pose: hand pointing down 15 cm above the table's near half, in view (rad).
HOME = hand_down_ik(0.38, 0.34, 0.90)


class Robot:
    """The loaded robot in one pybullet world: joints, limits and velocity control."""

    def __init__(self, client: Any, group: int, mask: int) -> None:
        self.client = client
        self.uid: int = client.loadURDF(urdf_path(), basePosition=[0, 0, 0], useFixedBase=True)
        names = {}
        for j in range(client.getNumJoints(self.uid)):
            info = client.getJointInfo(self.uid, j)
            names[info[1].decode()] = j
            names[info[12].decode()] = j  # child link name -> link index (= joint index)
        self.link_index = names
        self.joints = [names[n] for n in JOINT_NAMES]
        self.ee_link: int = names["ee"]
        for link in range(-1, client.getNumJoints(self.uid)):
            client.setCollisionFilterGroupMask(self.uid, link, group, mask)
            client.changeDynamics(self.uid, link, lateralFriction=0.6)
        for j in self.joints:
            client.changeDynamics(self.uid, j, linearDamping=0.0, angularDamping=0.0, jointDamping=0.0)

    def reset(self, q: np.ndarray) -> None:
        """Put the joints at ``q`` at rest (only after a rebuild; see world.py)."""
        for j, qi in zip(self.joints, q, strict=True):
            self.client.resetJointState(self.uid, j, float(qi), 0.0)
        self.command(np.zeros(N_JOINTS), q)

    def command(self, velocity: np.ndarray, q: np.ndarray, dt: float = 1.0 / 30.0) -> np.ndarray:
        """Send joint velocity targets (rad/s), cut so no joint crosses its limit within ``dt``."""
        lo = np.maximum((JOINT_LOWER - q) / dt, -VELOCITY_LIMITS)
        hi = np.minimum((JOINT_UPPER - q) / dt, VELOCITY_LIMITS)
        v = np.minimum(np.maximum(velocity, lo), hi)
        self.client.setJointMotorControlArray(
            self.uid,
            self.joints,
            self.client.VELOCITY_CONTROL,
            targetVelocities=v.tolist(),
            forces=EFFORT_LIMITS.tolist(),
        )
        return v

    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities (rad, rad/s)."""
        states = self.client.getJointStates(self.uid, self.joints)
        q = np.array([s[0] for s in states])
        qd = np.array([s[1] for s in states])
        return q, qd
