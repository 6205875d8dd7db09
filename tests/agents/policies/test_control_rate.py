"""The controllers take the control period from the env: at 60 Hz they keep their speeds and durations in
seconds (the naive motion's rests, the reach options' hand speed and length, the hand target's speed)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.controllers import control_period
from selfdisc_gym.agents.policies.hand import HandTarget
from selfdisc_gym.agents.policies.naive import NaiveConfig, NaiveMotion
from selfdisc_gym.agents.policies.reach import ReachConfig, ReachOptions

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)
from selfdisc_gym.robot import HOME, JOINT_LOWER, JOINT_UPPER, VELOCITY_LIMITS, hand_tip_fk
from selfdisc_gym.scenes import TABLE_CENTER

K = 6


def _track(q: np.ndarray, action: np.ndarray, dt: float) -> np.ndarray:
    """An arm that follows its velocity command perfectly for one control period."""
    return np.clip(q + action * VELOCITY_LIMITS * dt, JOINT_LOWER, JOINT_UPPER)


@pytest.mark.parametrize("hz", [30.0, 60.0])
def test_policies_read_the_control_period_of_the_env(hz: float) -> None:
    from selfdisc_gym.wrappers import SelfPerception

    env = SelfPerception(gym.make("SelfDiscover-v0", control_hz=hz))
    try:
        assert control_period(env) == pytest.approx(1.0 / hz)
        assert make_policy("naive", env, seed=0).dt == pytest.approx(1.0 / hz)
        assert make_policy("random-reach", env, seed=0).options.dt == pytest.approx(1.0 / hz)
    finally:
        env.close()


def test_a_policy_without_an_env_period_is_refused() -> None:
    class NoPeriod(gym.Env):
        observation_space = gym.spaces.Dict({"joint_pos": gym.spaces.Box(-1, 1, (6,))})
        action_space = gym.spaces.Box(-1, 1, (6,))

    with pytest.raises(ValueError, match="control period"):
        make_policy("naive", NoPeriod(), seed=0)


@pytest.mark.parametrize("hz", [30.0, 60.0])
def test_naive_rests_last_the_configured_seconds_at_any_control_rate(hz: float) -> None:
    dt, c = 1.0 / hz, NaiveConfig()
    policy, q, still = NaiveMotion(seed=3, dt=dt), HOME.copy(), []
    for _ in range(int(40 / dt)):  # 40 s
        a = policy({"joint_pos": q.astype(np.float32)})
        still.append(not a.any())
        q = _track(q, a, dt)
    edges = np.flatnonzero(np.diff(np.r_[0, np.array(still, int), 0]))
    seconds = (edges[1::2] - edges[::2]) * dt
    assert len(seconds) >= 4
    # each rest is one still phase (or two back to back), each of still_time seconds
    assert seconds.min() >= c.still_time[0] - dt and seconds.max() <= 2 * c.still_time[1] + dt


def _push(dt: float) -> tuple[float, float]:
    """(seconds the option lasts, the hand tip's highest speed in m/s) of one push, kinematically."""
    target = np.array([TABLE_CENTER[0], TABLE_CENTER[1] + 0.05])
    options = ReachOptions(lambda uv, z: target, K, dt=dt)
    rows = np.zeros((K, 8))
    rows[0, :3] = [1.0, 0.5, 0.5]
    q = HOME.copy()
    options.begin(0, rows, (120, 160), q)
    frames, speeds = 0, []
    while not options.done:
        tip = hand_tip_fk(q)
        q = _track(q, options.act({"joint_pos": q}), dt)
        speeds.append(np.linalg.norm(hand_tip_fk(q) - tip) / dt)
        frames += 1
    return frames * dt, float(max(speeds))


def test_a_reach_option_keeps_its_speed_and_length_in_seconds_at_60_hz() -> None:
    (t30, v30), (t60, v60) = _push(1.0 / 30.0), _push(1.0 / 60.0)
    assert v30 <= 1.05 * ReachConfig().travel_speed and v60 <= 1.05 * ReachConfig().travel_speed
    assert v60 == pytest.approx(v30, rel=0.1)
    assert t60 == pytest.approx(t30, rel=0.15)


@pytest.mark.parametrize("hz", [30.0, 60.0])
def test_a_hand_target_moves_the_tip_at_its_speed_limit_at_any_control_rate(hz: float) -> None:
    dt = 1.0 / hz
    controller = HandTarget(dt, repeat=int(hz))  # one decision held for a second
    q = HOME.copy()
    controller.start(np.array([0.5, 0.0, -1.0, 0.0]), {"joint_pos": q})
    start = hand_tip_fk(q)
    while not controller.done:
        q = _track(q, controller.act({"joint_pos": q}), dt)
    travelled = np.linalg.norm(hand_tip_fk(q) - start)
    # a second at most max_speed (0.4 m/s) along a nearly straight line: 0.3-0.4 m at either rate
    assert 0.75 * controller.config.max_speed < travelled <= 1.01 * controller.config.max_speed
