"""SlotPolicy (agents/policies/slot.py): one scorer shared by the working memory's slots."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces
from selfdisc_gym.agents.policies.slot import SlotPolicy
from selfdisc_gym.agents.training.settings import TrainSettings, policy_class, policy_net

K = 6


class _Slots(gym.Env):
    """Random object tables (about a third of the slots empty); the reward pays for option 2."""

    observation_space = spaces.Dict(
        {
            "objects": spaces.Box(0, 1, (K, 8), np.float32),
            "pushed": spaces.Box(0, 1, (K,), np.float32),
            "touching": spaces.Box(0, 1, (1,), np.float32),
        }
    )
    action_space = spaces.Discrete(K + 1)

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[dict, dict]:
        super().reset(seed=seed)
        return self._obs(), {}

    def _obs(self) -> dict[str, np.ndarray]:
        rows = self.np_random.random((K, 8)).astype(np.float32)
        rows[:, 0] = rows[:, 0] > 0.3
        pushed = (self.np_random.integers(0, 4, K) / 3).astype(np.float32)
        return {"objects": rows, "pushed": pushed, "touching": np.zeros(1, np.float32)}

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        return self._obs(), float(int(action) == 2), False, False, {}


def _probs(model: Any, obs: dict[str, np.ndarray]) -> np.ndarray:
    batch = {k: torch.as_tensor(v)[None] for k, v in obs.items()}
    with torch.no_grad():
        return model.policy.get_distribution(batch).distribution.probs[0].numpy()


@pytest.fixture(scope="module")
def model() -> Any:
    from stable_baselines3 import PPO

    m = PPO(SlotPolicy, _Slots(), n_steps=64, batch_size=32, seed=0, device="cpu")
    m.learn(256)  # trained a little, so the scorer is no longer uniform
    return m


def test_the_choice_follows_the_slots_content_not_their_order(model: Any) -> None:
    obs, _ = _Slots().reset(seed=3)
    obs["objects"][:, 0] = 1.0  # all valid, so that every slot's score counts
    perm = np.array([3, 1, 0, 5, 2, 4])
    p = _probs(model, obs)
    q = _probs(model, {"objects": obs["objects"][perm], "pushed": obs["pushed"][perm], "touching": obs["touching"]})
    assert np.ptp(p[:K]) > 1e-4  # the slots are scored differently ...
    np.testing.assert_allclose(q[:K], p[:K][perm], rtol=1e-5, atol=1e-7)  # ... by what they hold
    assert q[K] == pytest.approx(p[K], rel=1e-5)  # the sweep does not depend on the order either


def test_the_pushes_are_a_column_of_each_slots_row(model: Any) -> None:
    extractor = model.policy.features_extractor
    assert extractor.columns == ("pushed",) and extractor.slot_dim == 9 and extractor.rest_keys == ("touching",)
    obs, _ = _Slots().reset(seed=4)
    obs["objects"][:, 0] = 1.0
    obs["pushed"][:] = 0.0
    before = _probs(model, obs)
    obs["pushed"][2] = 1.0  # only slot 2's row changes ...
    after = _probs(model, obs)
    others = [0, 1, 3, 4, 5]
    ratio = after[others] / before[others]
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-5)  # ... so only slot 2's logit (and the sweep's) moves
    assert abs(after[2] - before[2]) > 1e-6


def test_an_empty_slot_is_never_chosen(model: Any) -> None:
    obs, _ = _Slots().reset(seed=5)
    obs["objects"][:, 0] = [1, 0, 1, 0, 0, 1]
    p = _probs(model, obs)
    assert p[[1, 3, 4]].max() < 1e-6
    assert p.sum() == pytest.approx(1.0, abs=1e-6)


def test_a_saved_slot_policy_loads_with_the_same_weights(model: Any, tmp_path: Path) -> None:
    from stable_baselines3 import PPO

    model.save(tmp_path / "slot.zip")
    loaded = PPO.load(tmp_path / "slot.zip", device="cpu")
    assert isinstance(loaded.policy, SlotPolicy) and loaded.policy.hidden == model.policy.hidden
    for a, b in zip(model.policy.state_dict().values(), loaded.policy.state_dict().values(), strict=False):
        assert torch.equal(a, b)


def test_slot_policy_rejects_spaces_it_cannot_score() -> None:
    from stable_baselines3 import PPO

    class _NoTable(_Slots):
        observation_space = spaces.Dict({"touching": spaces.Box(0, 1, (1,), np.float32)})

    class _WrongActions(_Slots):
        action_space = spaces.Discrete(K)

    for env, what in ((_NoTable(), "'objects'"), (_WrongActions(), r"Discrete\(7\)")):
        with pytest.raises(ValueError, match=what):
            PPO(SlotPolicy, env, device="cpu")


def test_policy_net_slot_scores_reach_options_and_observes_the_pushes() -> None:
    from selfdisc_gym.agents.policies.observation import POLICY_KEYS
    from selfdisc_gym.agents.training.settings import policy_keys

    slot = TrainSettings(policy_net="slot")
    assert policy_net(slot) == "slot" and policy_class(slot) is SlotPolicy
    assert policy_keys(slot) == (*POLICY_KEYS, "pushed", "swept")
    assert policy_class(TrainSettings()) == "MultiInputPolicy" and policy_keys(TrainSettings()) == POLICY_KEYS
    with pytest.raises(ValueError, match="--action reach"):
        policy_net(TrainSettings(action="joint", policy_net="slot"))
    with pytest.raises(ValueError, match="policy_net must be one of"):
        policy_net(TrainSettings(policy_net="cnn"))
