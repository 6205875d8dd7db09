"""Discovery bookkeeping for training logs and the training-time evaluation (reads ground truth).

`DiscoveryLog` sits on top of `SelfPerception` and scores, at every step, which usable objects the
perception has discovered so far, against the environment's ground truth in ``info``. It never touches
the observation or the reward: the intrinsic reward comes from the wrapper's beliefs only, and
this file exists so that the discovery rate can be *logged* beside it.

Discovery is scored exactly as the evaluation scores it, by `selfdisc_gym.agents.evaluation.metrics.DiscoveryTracker`
(``evaluation/metrics.py``: a usable object is discovered when a protoobject matched to it
has P(usable) (Eq. 5) above 0.5; anything else passing 0.5 is a false discovery, once per label).

It also slims ``info`` down to small scalars (dropping the per-pixel ``perception`` state and ``seg``,
keeping the intrinsic reward's raw terms as ``info["reward_terms"]``), so that subprocess workers do
not pickle a few hundred kilobytes per step through their pipes.
"""

from __future__ import annotations

from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from selfdisc_gym.agents.evaluation.metrics import DiscoveryTracker

#: Info keys too large to send through a worker's pipe every step.
_HEAVY_INFO_KEYS = ("perception", "seg")


class DiscoveryLog(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Add ``info["discovery"]`` = {discovered, total, rate, false, steps_to_all, steps} every step.

    ``steps_to_all`` is the number of steps taken when the last usable object was discovered (None until
    then; 0 when the scene has no usable object). ``false`` counts the distinct labels falsely
    discovered. With ``slim=True`` the heavy info keys are dropped after scoring.

    Raises:
        ValueError: when ``info`` lacks ``objects`` (reset), ``seg`` or ``perception`` (step).
    """

    def __init__(self, env: gym.Env, slim: bool = True) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, slim=slim)
        super().__init__(env)
        self.slim = slim
        self.tracker = DiscoveryTracker([])
        self._steps = 0

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        if "objects" not in info:
            raise ValueError("DiscoveryLog: reset info lacks 'objects'; expected SelfDiscover ground truth")
        self.tracker = DiscoveryTracker(info["objects"])
        self._steps = 0
        return obs, self._finish(info)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        for key in ("seg", "perception"):
            if key not in info:
                raise ValueError(
                    f"DiscoveryLog: info lacks {key!r}; expected SelfDiscover ground truth under SelfPerception"
                )
        self.tracker.update(self._steps, info["perception"].get("protoobjects", []), np.asarray(info["seg"]))
        return obs, reward, terminated, truncated, self._finish(info)

    def _finish(self, info: dict) -> dict:
        """Attach the discovery summary; drop the heavy keys when slimming."""
        total = len(self.tracker.usable)
        found = len(self.tracker.discovered)
        out = {k: v for k, v in info.items() if not (self.slim and k in _HEAVY_INFO_KEYS)}
        terms = info.get("perception", {}).get("reward_terms")
        if isinstance(terms, dict):  # the raw intrinsic terms, kept for the logs
            out["reward_terms"] = dict(terms)
        out["discovery"] = {
            "discovered": found,
            "total": total,
            "rate": found / total if total else 1.0,
            "false": len(self.tracker.false),
            "steps_to_all": self.tracker.steps_to_all,
            "steps": self._steps,
        }
        return out
