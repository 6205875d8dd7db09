"""Checks of command-line values made before the first run, so that a bad value fails at once.

Each raises ValueError naming the option, the value and what is expected. `selfdisc eval`
(``evaluation/evaluate.py``) and `selfdisc train` (``training/train.py``) call them before any episode.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

from selfdisc_gym.scenes import is_scene_name, suite_names, unknown_scene_message

#: Most seeds one command accepts (a count N gives seeds 0..N-1).
MAX_SEEDS = 1000
#: Largest seed value (numpy and gymnasium take any non-negative integer; this keeps it a 32-bit int).
MAX_SEED = 2**31 - 1
#: Most steps per episode (900 is the registered 30 s limit).
MAX_STEPS = 100_000
#: Most worker processes of `selfdisc train`.
MAX_ENVS = 64


def scene_names(names: Iterable[Any], option: str) -> list[str]:
    """``names`` if every one names a scene (``selfdisc_gym.scenes.is_scene_name``), else the first unknown
    one with the known names listed."""
    names = list(names)
    if not names:
        raise ValueError(f"{option}: expected at least one scene name, got none")
    for name in names:
        if not is_scene_name(name):
            raise ValueError(f"{option}: {unknown_scene_message(name)}")
    return names


def seed_count(n: int, option: str) -> int:
    """A count N of seeds (0..N-1): 1 <= N <= `MAX_SEEDS`."""
    if not 1 <= n <= MAX_SEEDS:
        raise ValueError(f"{option}: expected a count of seeds between 1 and {MAX_SEEDS}, got {n}")
    return n


def seed_values(seeds: Sequence[int], option: str) -> list[int]:
    """Seeds each in 0..`MAX_SEED`, at most `MAX_SEEDS` of them."""
    seeds = list(seeds)
    if len(seeds) > MAX_SEEDS:
        raise ValueError(f"{option}: expected at most {MAX_SEEDS} seeds, got {len(seeds)}")
    bad = [s for s in seeds if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s <= MAX_SEED]
    if bad:
        raise ValueError(f"{option}: expected seeds between 0 and {MAX_SEED}, got {bad[0]!r}")
    return seeds


def integer(value: Any, option: str, low: int, high: int) -> int:
    """An int in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ValueError(f"{option}: expected an integer between {low} and {high}, got {value!r}")
    return value


def finite(value: Any, option: str) -> float:
    """A finite number."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{option}: expected a finite number, got {value!r}")
    return float(value)


def training_scenes(settings: Any) -> tuple[str, ...]:
    """The scenes a training draws from (a `TrainSettings`'): the suite's names, then ``scenes``; at least
    one. Here, below both `selfdisc train` (``training/settings.py`` re-exports it) and
    `train_settings`, so that this module imports nothing of ``training``."""
    suite = tuple(suite_names(settings.suite)) if settings.suite is not None else ()
    scenes = tuple(dict.fromkeys(suite + settings.scenes))
    if not scenes:
        raise ValueError("training scenes: --suite none needs at least one scene in --scenes")
    return scenes


def train_settings(settings: Any, scenes: bool = True) -> None:
    """Every field of a `TrainSettings` that can be checked without building an env (``scenes``: also
    the training and held-out scene names, when the default env factory will build them)."""
    if scenes:
        scene_names(training_scenes(settings), "--suite / --scenes")
        scene_names(settings.eval_scenes, "--eval-scenes")
    seed_values(list(settings.eval_seeds), "--eval-seeds")
    integer(settings.seed, "--seed", 0, MAX_SEED)
    integer(settings.timesteps, "--timesteps", 1, 10**10)
    integer(settings.n_envs, "--n-envs", 1, MAX_ENVS)
    integer(settings.episode_steps, "--episode-steps", 1, MAX_STEPS)
    integer(settings.eval_steps, "--eval-steps", 1, MAX_STEPS)
    integer(settings.action_repeat, "--action-repeat", 1, 1000)
    integer(settings.eval_freq, "--eval-freq", 0, 10**10)
    integer(settings.checkpoint_freq, "--checkpoint-freq", 1, 10**10)
    integer(settings.torch_threads, "--torch-threads", 1, 1024)
    finite(settings.intrinsic_weight, "--intrinsic-weight")
    integer(settings.imitate_decisions, "--imitate-decisions", 1, 10**7)
    integer(settings.imitate_epochs, "--imitate-epochs", 1, 10**4)
    finite(settings.imitate_lr, "--imitate-lr")
    if not settings.imitate_lr > 0:
        raise ValueError(f"--imitate-lr: expected a number > 0, got {settings.imitate_lr!r}")
    for name, weight in settings.reward_weights:
        finite(weight, f"--reward-weights {name}")
    for level in settings.reward_thresholds or ():
        finite(level, "--reward-thresholds")
        if not 0 < level < 1:
            raise ValueError(f"--reward-thresholds: expected P(usable) levels in (0, 1), got {level!r}")
