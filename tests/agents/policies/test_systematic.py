"""The scripted `systematic` explorer: push every candidate once, first attended first, then sweep; by id, not slot."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.agents.policies.systematic import SystematicConfig, choose

K = 6
CONFIG = SystematicConfig()


def _rows(*slots: tuple[float, float, float]) -> np.ndarray:
    """Rows [valid, cx, cy, w, h, p_self, p_usable, p_moving]; each slot given as (p_self, p_usable, area)."""
    rows = np.zeros((K, 8), np.float32)
    for i, (p_self, p_usable, area) in enumerate(slots):
        side = np.sqrt(area)
        rows[i] = [1, 0.5, 0.5, side, side, p_self, p_usable, 0]
    return rows


def test_pushes_the_unpushed_candidates_first_attended_first_whatever_their_slot() -> None:
    rows = _rows((0.1, 0.1, 0.01), (0.1, 0.1, 0.01), (0.1, 0.1, 0.01))
    ids = np.array([9, 4, 7, -1, -1, -1])
    assert choose(rows, ids, {}, True, CONFIG) == 1  # id 4
    assert choose(rows, ids, {4: 1}, False, CONFIG) == 2  # then id 7
    # the same protoobjects in other slots: the same choice by id
    perm = [2, 0, 1, 3, 4, 5]
    assert choose(rows[perm], ids[perm], {4: 1}, False, CONFIG) == perm.index(2)


def test_skips_the_arm_the_discovered_the_background_and_empty_slots() -> None:
    rows = _rows((0.9, 0.1, 0.01), (0.1, 0.8, 0.01), (0.1, 0.1, 0.5), (0.1, 0.1, 0.01))
    rows[3, 0] = 0.0  # not valid
    assert choose(rows, np.array([0, 1, 2, 3, -1, -1]), {}, True, CONFIG) == K  # nothing to push: sweep


def test_a_second_push_waits_for_a_sweep_and_a_third_never_comes() -> None:
    rows = _rows((0.1, 0.1, 0.01))
    ids = np.array([3, -1, -1, -1, -1, -1])
    assert choose(rows, ids, {3: 1}, False, CONFIG) == K  # pushed once, last decision a push: sweep
    assert choose(rows, ids, {3: 1}, True, CONFIG) == 0  # after the sweep: the retry
    assert choose(rows, ids, {3: 2}, True, CONFIG) == K  # max_pushes reached


def test_bad_input_and_config_raise() -> None:
    with pytest.raises(ValueError, match="ids"):
        choose(_rows(), np.array([1, 2]), {}, True, CONFIG)
    with pytest.raises(ValueError, match="max_pushes"):
        SystematicConfig(max_pushes=0)
    with pytest.raises(ValueError, match="max_self"):
        SystematicConfig(max_self=0.0)


def test_systematic_is_a_policy_name_and_plays_on_the_real_env() -> None:
    import gymnasium as gym
    from selfdisc_gym.agents.policies import BUILTIN, make_policy
    from selfdisc_gym.agents.policies.systematic import SystematicReach
    from selfdisc_gym.wrappers import SelfPerception

    assert "systematic" in BUILTIN
    env = SelfPerception(gym.make("selfdisc_gym:SelfDiscover-v0", max_episode_steps=200))
    try:
        policy = make_policy("systematic", env, seed=0)
        assert isinstance(policy, SystematicReach)
        obs, _ = env.reset(seed=0, options={"scene": "proc-val-3"})
        policy.reset(seed=0)
        for _ in range(120):
            action = policy(obs)
            assert action.shape == (6,) and np.all(np.abs(action) <= 1)
            obs, *_ = env.step(action)
        assert policy.driver.memory is not None and sum(policy.driver.memory.counts.values()) >= 1
    finally:
        env.close()
