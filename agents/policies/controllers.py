"""Hold each policy action for several control steps (a policy deciding at 30/k Hz).

A velocity command held for k frames moves the arm k times as far per decision as one frame, so a
learning agent's early, random actions sweep the table instead of jittering in place, and the credit
for a push lands fewer decisions after its cause. The environment still runs, and the perception still
sees, every frame. `ActionRepeat` is the training-side wrapper; `selfdisc_gym.agents.training.train.LearnedPolicy`
holds its action the same number of calls, so the evaluation (which calls the policy every frame)
replays exactly what was trained.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym

#: Info keys whose per-frame values are summed over the held frames (the reward's parts).
SUMMED_INFO_KEYS = ("intrinsic_reward",)
#: Info keys holding a dict of per-frame reward terms, summed term by term.
SUMMED_TERM_KEYS = ("intrinsic_terms", "reward_terms")


class RewardParts:
    """Sums the reward and its parts in ``info`` over several frames (one held action, one option)."""

    def __init__(self) -> None:
        self.total = 0.0
        self.sums: dict[str, float] = {}
        self.terms: dict[str, dict[str, float]] = {}

    def add(self, reward: SupportsFloat, info: dict) -> None:
        self.total += float(reward)
        for key in SUMMED_INFO_KEYS:
            if key in info:
                self.sums[key] = self.sums.get(key, 0.0) + float(info[key])
        for key in SUMMED_TERM_KEYS:
            if isinstance(info.get(key), dict):
                acc = self.terms.setdefault(key, {})
                for name, value in info[key].items():
                    acc[name] = acc.get(name, 0.0) + float(value)

    def info(self, last: dict) -> dict:
        """The last frame's info with the summed parts in place of its own."""
        info = dict(last)
        info.update(self.sums)
        info.update(self.terms)
        return info


class ActionRepeat(gym.Wrapper):
    """Apply each action for ``repeat`` frames; return the last observation and the summed reward.

    The reward parts in ``info`` (``intrinsic_reward`` and a dict of terms) are summed like the reward,
    so that logged parts still add up to the returned reward. An episode end inside the hold stops it.

    Raises:
        ValueError: ``repeat`` is not a positive integer.
    """

    def __init__(self, env: gym.Env, repeat: int) -> None:
        super().__init__(env)
        if not isinstance(repeat, int) or repeat < 1:
            raise ValueError(f"ActionRepeat: repeat must be a positive integer, got {repeat!r}")
        self.repeat = repeat

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        parts = RewardParts()
        for _ in range(self.repeat):
            obs, reward, terminated, truncated, info = self.env.step(action)
            parts.add(reward, info)
            if terminated or truncated:
                break
        return obs, parts.total, terminated, truncated, parts.info(info)
