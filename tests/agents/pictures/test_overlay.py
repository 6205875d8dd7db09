"""`OverlayRender` (agents/pictures/overlay.py): the render of a perception-wrapped env is its overlay panel."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.agents.pictures.overlay import OverlayRender, frame_panel
from selfdisc_gym.wrappers import SelfPerception


def test_render_is_the_frame_panel_of_the_last_frame_and_the_stack_passes_unchanged() -> None:
    plain = SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=5))
    env = OverlayRender(SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=5)))
    try:
        assert env.render_mode == "rgb_array" and env.metadata["render_modes"] == ["rgb_array"]
        with pytest.raises(RuntimeError, match="reset"):
            env.render()
        obs, info = env.reset(seed=0)
        ref, _ = plain.reset(seed=0)
        assert np.array_equal(np.asarray(env.render()), frame_panel(obs["image"], info["perception"], "frame 0"))
        obs, reward, *_, info = env.step(np.full(6, 0.5, np.float32))
        ref, ref_reward, *_ = plain.step(np.full(6, 0.5, np.float32))
        assert np.array_equal(np.asarray(env.render()), frame_panel(obs["image"], info["perception"], "frame 1"))
        assert reward == ref_reward and all(np.array_equal(obs[k], ref[k]) for k in ref)
    finally:
        env.close()
        plain.close()


def test_a_render_without_the_perception_below_is_refused() -> None:
    env = OverlayRender(gym.make("SelfDiscover-v0", max_episode_steps=5))
    try:
        with pytest.raises(ValueError, match=r"OverlayRender: expected SelfPerception's .*info\['perception'\]"):
            env.reset(seed=0)
    finally:
        env.close()
    with pytest.raises(ValueError, match="scale: expected a positive integer, got 0"):
        OverlayRender(gym.make("SelfDiscover-v0"), scale=0)
