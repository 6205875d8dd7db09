"""Draw a training scene for every episode from a fixed list, with the wrapper's own generator.

`SceneSampler` passes ``options={"scene": name}`` to the wrapped env's ``reset`` (the environment's
contract, ``docs/ARCHITECTURE.md``). The generator is seeded from the first seeded ``reset`` so that a worker
seeded with the same number draws the same sequence of scenes; ``random`` layouts themselves come from
the environment's own generator. A suite's name in the list (``proc-train``, ``selfdisc_gym/procedural.py``)
stands for all its scenes.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from selfdisc_gym.scenes import SUITES, suite_names


def expand_suites(scenes: list[str] | tuple[str, ...]) -> tuple[str, ...]:
    """``scenes`` with each suite name replaced by the suite's scene names (duplicates dropped, order kept)."""
    out: list[str] = []
    for name in scenes:
        out += suite_names(name) if name in SUITES else [name]
    return tuple(dict.fromkeys(out))


class SceneSampler(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Reset the wrapped env into a scene drawn uniformly from ``scenes`` (unless options name one); a
    suite's name stands for its scenes (`expand_suites`).

    Raises:
        ValueError: ``scenes`` is empty or holds something that is not a non-empty string.
    """

    def __init__(self, env: gym.Env, scenes: list[str] | tuple[str, ...]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, scenes=scenes)
        super().__init__(env)
        scenes = tuple(scenes)
        if not scenes or not all(isinstance(s, str) and s for s in scenes):
            raise ValueError(f"SceneSampler: scenes must be a non-empty list of scene names, got {scenes!r}")
        self.scenes = expand_suites(scenes)
        self._rng = np.random.default_rng()
        self.scene: str | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        options = dict(options or {})
        if "scene" not in options:
            options["scene"] = self.scenes[int(self._rng.integers(len(self.scenes)))]
        self.scene = options["scene"] if isinstance(options["scene"], str) else None
        return self.env.reset(seed=seed, options=options)
