"""`curious`: expected information gain under Eq. 5's likelihoods, per expected frame; its choices on synthetic slots."""

from __future__ import annotations

import numpy as np
import pytest
from selfdisc_gym.agents.policies.curious import (
    CuriousConfig,
    CuriousReach,
    after_reading,
    entropy,
    expected_gain,
)
from selfdisc_gym.agents.policies.push_outcome import DISPLACED, STAYED, LogisticEnsemble, OutcomeModel
from selfdisc_gym.agents.policies.slot_features import COLUMN, FEATURES
from selfdisc_gym.wrappers.perception import PerceptionConfig
from selfdisc_gym.wrappers.usability import usability_tensor

K = 6
PERCEPTION = PerceptionConfig()
TENSOR = usability_tensor(PERCEPTION.usability, (0.05, 0.8))


def test_entropy_in_bits() -> None:
    assert entropy(np.array([0.0, 0.5, 1.0])) == pytest.approx([0.0, 1.0, 0.0])


def test_a_displaced_reading_raises_and_a_stayed_one_lowers_p_usable_to_the_clamps() -> None:
    p = np.array([0.1])
    up = after_reading(p, np.array([0.0]), 1, 10, TENSOR, PERCEPTION)
    down = after_reading(p, np.array([0.0]), 0, 10, TENSOR, PERCEPTION)
    assert up[0] == pytest.approx(PERCEPTION.usability.p_max)
    assert down[0] == pytest.approx(PERCEPTION.usability.p_min)
    # one frame: Eq. 5's likelihood ratio for an outbody displaced reading, (0.85 * 0.53) / (0.15 * 0.5)
    one = after_reading(p, np.array([0.0]), 1, 1, TENSOR, PERCEPTION)[0]
    assert one / (1 - one) == pytest.approx((0.1 / 0.9) * (0.85 * 0.53) / (0.15 * 0.5))


def test_expected_gain_is_zero_for_a_push_never_read_and_largest_for_a_likely_mover() -> None:
    p, p1, p0 = np.full(3, 0.1), np.full(3, 0.99), np.full(3, 0.05)
    gain = expected_gain(p, np.array([0.0, 1.0, 1.0]), np.array([0.5, 0.9, 0.1]), p1, p0)
    assert gain[0] == 0.0
    assert gain[1] > gain[2] > 0  # the same reading rate: a likely mover teaches more (to p1's low entropy)
    # r [H(p) - d H(p1) - (1 - d) H(p0)] by hand
    assert gain[1] == pytest.approx(entropy(0.1) - 0.9 * entropy(0.99) - 0.1 * entropy(0.05))


def test_bad_config_names_the_field() -> None:
    with pytest.raises(ValueError, match="reading_frames"):
        CuriousConfig(reading_frames=0)
    with pytest.raises(ValueError, match="bonus"):
        CuriousConfig(bonus=-1.0)
    with pytest.raises(ValueError, match="stayed_below"):
        CuriousConfig(stayed_below=0.6)
    with pytest.raises(ValueError, match="max_pushes"):
        CuriousConfig(max_pushes=0)


def _height_model() -> OutcomeModel:
    """Always read; displaced iff the slot stands (weight on ``height``), members in agreement."""
    from selfdisc_gym.agents.policies.push_outcome import INPUTS

    read = np.zeros((2, len(INPUTS) + 1))
    read[:, -1] = 10.0
    disp = np.zeros((2, len(INPUTS) + 1))
    disp[:, INPUTS.index("height")] = 100.0
    disp[:, -1] = -5.0
    return OutcomeModel(LogisticEnsemble(read), LogisticEnsemble(disp))


class _Slots:
    def __init__(self, heights: list[float]) -> None:
        self.heights = heights

    def __call__(self, obs: dict, pushes: dict | None = None) -> np.ndarray:
        rows = np.zeros((K, len(FEATURES)))
        rows[: len(self.heights), COLUMN["valid"]] = 1.0
        rows[: len(self.heights), COLUMN["height"]] = self.heights
        return rows


def _policy(heights: list[float], ids: list[int], config: CuriousConfig | None = None) -> CuriousReach:
    def unproject(uv: np.ndarray, z: float) -> np.ndarray:
        return np.array([0.5 + 0.001 * uv[0], 0.001 * uv[1]])

    policy = CuriousReach(
        unproject,
        K,
        lambda: np.array(ids + [-1] * (K - len(ids))),
        _Slots(heights),
        PERCEPTION,
        model=_height_model(),
        seed=0,
        config=config,
        dt=1 / 30,
    )
    policy.reset(seed=0)
    return policy


def _obs(n: int, p_usable: float = 0.1) -> dict:
    objects = np.zeros((K, 8), np.float32)
    for i in range(n):
        objects[i] = [1, 0.5, 0.5, 0.05, 0.05, 0.1, p_usable, 0.0]
    return {"objects": objects, "image": np.zeros((48, 64, 3), np.uint8), "joint_pos": np.zeros(6, np.float32)}


def test_pushes_the_standing_slot_first_whatever_its_id_then_sweeps() -> None:
    policy = _policy([0.0, 0.2, 0.0], [3, 7, 5])
    assert policy.decide(_obs(3)) == 1  # id 7 stands: predicted displaced, the largest gain
    assert np.isnan(policy.scores[3:]).all() and np.argmax(np.nan_to_num(policy.scores, nan=-1)) == 1
    # nothing worth a push at this threshold: sweep
    strict = _policy([0.0, 0.2, 0.0], [3, 7, 5], CuriousConfig(min_gain=1.0))
    assert strict.decide(_obs(3)) == K
    # every candidate already believed usable: no candidate, sweep
    assert policy.decide(_obs(3, p_usable=0.9)) == K


def test_labels_the_last_push_by_its_p_usable_at_the_next_decision_and_learns() -> None:
    policy = _policy([0.2, 0.0], [3, 4])
    policy.model = OutcomeModel.fresh(members=2, l2=0.01, seed=0)
    first = policy.decide(_obs(2))
    policy.driver.memory.record(first, np.array([3, 4, -1, -1, -1, -1]))
    after = _obs(2)
    after["objects"][first, 6] = 0.05 if first == 1 else 0.95  # the perception read it stayed / displaced
    policy.decide(after)
    assert len(policy.log) == 1
    assert policy.log[0][1] == (STAYED if first == 1 else DISPLACED)


def test_curious_is_a_policy_name_and_plays_on_the_real_env() -> None:
    import gymnasium as gym
    from selfdisc_gym.agents.policies import BUILTIN, make_policy
    from selfdisc_gym.wrappers import SelfPerception

    assert "curious" in BUILTIN
    env = SelfPerception(gym.make("selfdisc_gym:SelfDiscover-v0", max_episode_steps=200, depth=True))
    try:
        policy = make_policy("curious", env, seed=0)
        assert isinstance(policy, CuriousReach)
        obs, _ = env.reset(seed=0, options={"scene": "proc-val-3"})
        policy.reset(seed=0)
        for _ in range(60):
            action = policy(obs)
            assert action.shape == (6,) and np.all(np.abs(action) <= 1)
            obs, *_ = env.step(action)
        assert np.isfinite(policy.scores).any()  # it scored at least one candidate
    finally:
        env.close()


def test_the_shipped_outcome_model_loads_and_reads_the_inputs() -> None:
    from selfdisc_gym.agents.policies.curious import shipped_outcome_model
    from selfdisc_gym.agents.policies.push_outcome import INPUTS

    model = shipped_outcome_model()
    assert model.read.prior.shape == (5, len(INPUTS) + 1) and model.displace.prior.shape == (5, len(INPUTS) + 1)
    assert np.isfinite(model.read.prior).all() and np.abs(model.read.prior).max() > 0  # fitted, not fresh
