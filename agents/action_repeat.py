"""Hold each policy action for several control steps (a policy deciding at 30/k Hz).

A velocity command held for k frames moves the arm k times as far per decision as one frame, so a
learning agent's early, random actions sweep the table instead of jittering in place, and the credit
for a push lands fewer decisions after its cause. The environment still runs, and the perception still
sees, every frame. `ActionRepeat` is the training-side wrapper; `selfdisc_gym.agents.train.LearnedPolicy`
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
        total = 0.0
        sums: dict[str, float] = {}
        terms: dict[str, dict[str, float]] = {}
        for _ in range(self.repeat):
            obs, reward, terminated, truncated, info = self.env.step(action)
            total += float(reward)
            for key in SUMMED_INFO_KEYS:
                if key in info:
                    sums[key] = sums.get(key, 0.0) + float(info[key])
            for key in SUMMED_TERM_KEYS:
                if isinstance(info.get(key), dict):
                    acc = terms.setdefault(key, {})
                    for name, value in info[key].items():
                        acc[name] = acc.get(name, 0.0) + float(value)
            if terminated or truncated:
                break
        info = dict(info)
        info.update(sums)
        info.update(terms)
        return obs, total, terminated, truncated, info
