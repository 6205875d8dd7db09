"""The naive preprogrammed motion (the paper's Sec. V-B baseline) and the random motion."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.agents.policies.naive import NaiveMotion, RandomMotion

from selfdisc_gym.robot import HOME, JOINT_LOWER, JOINT_UPPER, SHOULDER, VELOCITY_LIMITS, hand_tip_fk
from selfdisc_gym.scenes import OBJECT_AREA, TABLE_TOP, table_to_world

DT = 1.0 / 30.0


def _kinematic_run(policy: NaiveMotion | RandomMotion, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Feed the policy the joint angles of an arm that tracks its velocity commands perfectly."""
    q = HOME.copy()
    qs, actions = [], []
    for _ in range(steps):
        a = policy({"joint_pos": q.astype(np.float32)})
        actions.append(a)
        q = np.clip(q + a * VELOCITY_LIMITS * DT, JOINT_LOWER, JOINT_UPPER)
        qs.append(q.copy())
    return np.array(qs), np.array(actions)


def test_actions_are_float32_in_the_unit_box_and_read_only_joint_pos() -> None:
    policy = NaiveMotion(seed=0, dt=DT)
    _, actions = _kinematic_run(policy, 300)  # the observations hold nothing but joint_pos
    assert actions.dtype == np.float32 and actions.shape == (300, 6)
    assert actions.min() >= -1.0 and actions.max() <= 1.0
    assert np.abs(actions).max() > 0.1  # it does move


def test_same_seed_same_motion_other_seed_other_motion_and_reset_restarts() -> None:
    qa, aa = _kinematic_run(NaiveMotion(seed=5, dt=DT), 200)
    qb, ab = _kinematic_run(NaiveMotion(seed=5, dt=DT), 200)
    _, ac = _kinematic_run(NaiveMotion(seed=6, dt=DT), 200)
    assert np.array_equal(aa, ab) and not np.array_equal(aa, ac)
    policy = NaiveMotion(seed=5, dt=DT)
    _kinematic_run(policy, 50)
    policy.reset(seed=5)
    _, again = _kinematic_run(policy, 200)
    assert np.array_equal(again, aa)


def test_motion_is_smooth_and_has_still_phases() -> None:
    fractions = []
    for seed in range(4):
        _, actions = _kinematic_run(NaiveMotion(seed=seed, dt=DT), 900)
        still = np.all(actions == 0.0, axis=1)
        fractions.append(still.mean())
        # still phases last: runs of at least 0.8 s
        edges = np.flatnonzero(np.diff(np.r_[0, still.astype(int), 0]))
        runs = edges[1::2] - edges[::2]
        assert len(runs) >= 3 and runs.min() >= 24
        # smooth: the commanded joint speeds change little from one step to the next while moving
        moving = ~still[1:] & ~still[:-1]
        jumps = np.abs(np.diff(actions, axis=0))[moving]
        assert np.percentile(jumps, 99) < 0.15
    # commanded rests; the env's arm_moving is False a little more often (slow turns, see the env test)
    assert 0.1 <= np.mean(fractions) <= 0.3, fractions


def test_sweeps_pass_low_over_the_whole_objects_area() -> None:
    qs, _ = _kinematic_run(NaiveMotion(seed=2, dt=DT), 900)
    tips = np.array([hand_tip_fk(q) for q in qs])
    low = tips[:, 2] < TABLE_TOP + 0.035  # below the top of every paper object (>= 6 cm tall)
    assert low.mean() > 0.4
    assert tips[:, 2].min() > TABLE_TOP + 0.005  # never drives the hand into the table
    xs = np.linspace(*OBJECT_AREA[0], 8)
    ys = np.linspace(*OBJECT_AREA[1], 10)
    grid = np.array([table_to_world((x, y)) for x in xs for y in ys])
    dist = np.linalg.norm(grid[:, None, :] - tips[low][None, :, :2], axis=2).min(axis=1)
    assert (dist < 0.04).mean() > 0.85  # nearly every spot of the area is swept within 4 cm


def test_a_sweep_keeps_its_distance_from_the_shoulder() -> None:
    qs, actions = _kinematic_run(NaiveMotion(seed=3, dt=DT), 600)
    tips = np.array([hand_tip_fk(q) for q in qs])
    r = np.hypot(tips[:, 0] - SHOULDER[0], tips[:, 1] - SHOULDER[1])
    pan_only = (np.abs(actions[:, 0]) > 0.05) & np.all(np.abs(actions[:, 1:4]) < 0.01, axis=1)
    assert pan_only.sum() > 100  # most sweeps swing the shoulder pan alone: a joint-space sweep
    assert np.std(np.diff(r)[pan_only[1:]]) < 0.002


def test_random_motion_is_uniform_and_seeded() -> None:
    a = np.array([RandomMotion(seed=0)({}) for _ in range(1)])
    policy = RandomMotion(seed=0)
    actions = np.array([policy({}) for _ in range(4000)])
    assert actions.dtype == np.float32 and actions.min() >= -1 and actions.max() <= 1
    assert np.abs(actions.mean(axis=0)).max() < 0.05
    assert actions.std(axis=0) == pytest.approx(np.full(6, 1 / np.sqrt(3)), abs=0.03)
    assert np.array_equal(a[0], actions[0])
    policy.reset(seed=0)
    assert np.array_equal(policy({}), actions[0])


def test_naive_motion_touches_and_pushes_the_object_of_paper_2() -> None:
    """15 s of naive motion push the can (the coverage over all paper scenes: benchmarks/naive_coverage.py)."""
    from selfdisc_gym.env import SelfDiscoverEnv

    env = SelfDiscoverEnv(scene="paper-2")
    try:
        obs, info = env.reset(seed=1)
        policy = NaiveMotion(seed=1, dt=env.dt)
        touched = still = 0
        for _ in range(450):
            obs, _, _, _, info = env.step(policy(obs))
            touched += 2 in info["touching"]
            still += not info["arm_moving"]
    finally:
        env.close()
    assert touched > 0 and info["objects"][0]["moved"]
    assert 0.15 * 450 < still < 0.45 * 450  # frames with a static arm
