"""The evaluation's env: the registered env with its depth image inside the perception wrapper.

One module that both evaluation paths import, the serial and Ray runs of ``parallel.py`` and the
policy check of ``evaluate.py`` (which re-exports ``make_env``), so that neither imports the other for it.
"""

from __future__ import annotations

from typing import Any


def make_env(steps: int) -> Any:
    """The registered env (default noise, with its depth image) inside the perception wrapper."""
    import gymnasium as gym
    from selfdisc_gym.wrappers import SelfPerception

    import selfdisc_gym  # noqa: F401  (registration)

    return SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=steps, depth=True))
