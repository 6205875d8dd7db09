"""selfdisc-gym: robot self-detection and object discovery from multisensory cues.

Importing this package only registers the environment (string entry point, no pybullet import):

    import gymnasium as gym
    import selfdisc_gym  # noqa: F401
    env = gym.make("SelfDiscover-v0")

``gym.make("selfdisc_gym:SelfDiscover-v0")`` imports the package first, which subprocess workers need.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

__version__ = "0.15.0.dev0"

#: Episode length of the registered env in control steps (30 Hz): 30 seconds of robot time.
MAX_EPISODE_STEPS = 900

if "SelfDiscover-v0" not in registry:  # idempotent
    register(
        id="SelfDiscover-v0",
        entry_point="selfdisc_gym.env:SelfDiscoverEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )

__all__ = ["MAX_EPISODE_STEPS", "__version__"]
