"""The environment's and the wrapper's cases of ``scripts/reliability.py``: constructor arguments, scene
specs, observations, configs, memory over many resets and a long episode (each one run, not quoted)."""

from __future__ import annotations

import functools
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

HERE = Path(__file__).resolve().parent


def first_line(error: BaseException) -> str:
    """``Type: the first line of the message``, at most 220 characters."""
    text = str(error).strip().splitlines()[0] if str(error).strip() else ""
    return f"{type(error).__name__}: {text}"[:220]


def refused(call: Callable[[], Any], expect: str = "") -> tuple[str, bool]:
    """Run ``call``; promised: it raises ValueError (a TypeError for a value of the wrong type) naming
    ``expect`` (the field)."""
    try:
        call()
    except (ValueError, TypeError) as error:
        return f"refused: {first_line(error)}", expect in str(error)
    except Exception as error:  # a bare TypeError, KeyError ... is what the project promises not to show
        return f"unexpected {first_line(error)}", False
    return "accepted", False


_refused = refused


def _make(**kwargs: Any) -> Any:
    from selfdisc_gym.env import SelfDiscoverEnv

    env = SelfDiscoverEnv(**kwargs)
    env.close()
    return env


def _reset(scene: Any = None, options: Any = None) -> Any:
    from selfdisc_gym.env import SelfDiscoverEnv

    env = SelfDiscoverEnv()
    try:
        return env.reset(seed=0, options=options if options is not None else {"scene": scene})
    finally:
        env.close()


def _box(xy: tuple[float, float], **extra: Any) -> dict[str, Any]:
    spec = {"shape": "box", "size": [0.03, 0.03, 0.03], "rgba": [1, 0, 0, 1], "xy": list(xy), "kind": "movable"}
    return {**spec, **extra}


def tolerated(call: Callable[[], Any], expect: str) -> tuple[str, bool]:
    """Run ``call`` (a wrapper step); promised: a warning naming ``expect`` and finite outputs."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            obs, reward, *_ = call()
        except Exception as error:
            return f"unexpected {first_line(error)}", False
    said = [str(w.message) for w in caught if expect in str(w.message)]
    added = ("self_map", "objects", "body_moving", "touching")  # the wrapper's outputs (the env's keys pass through)
    finite = bool(np.isfinite(reward)) and all(np.isfinite(np.asarray(obs[k], float)).all() for k in added)
    text = f"warned ({said[0] if said else 'no warning'}); the perception's outputs and the reward finite: {finite}"
    return text, bool(said) and finite


class _Broken(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Breaks the step observation: ``edit(obs)`` is applied to every step's observation."""

    def __init__(self, env: gym.Env, edit: Callable[[dict], None]) -> None:
        gym.utils.RecordConstructorArgs.__init__(self, edit=edit)
        super().__init__(env)
        self.edit = edit

    def step(self, action: Any) -> Any:
        obs, *rest = self.env.step(action)
        obs = dict(obs)
        self.edit(obs)
        return (obs, *rest)


def _wrapped_step(edit: Callable[[dict], None]) -> Any:
    from selfdisc_gym.wrappers import SelfPerception

    from selfdisc_gym.env import SelfDiscoverEnv

    env = SelfPerception(_Broken(SelfDiscoverEnv(), edit))
    try:
        env.reset(seed=0)
        return env.step(env.action_space.sample())
    finally:
        env.close()


def _nan_force(obs: dict) -> None:
    obs["force"] = np.full_like(obs["force"], np.nan)


def _short_force(obs: dict) -> None:
    obs["force"] = obs["force"][:10]


def rss(resets: int) -> tuple[str, bool]:
    """benchmarks/reset_memory.py on paper-9."""
    run = subprocess.run(
        [
            sys.executable,
            str(HERE.parent / "benchmarks" / "reset_memory.py"),
            "--scene",
            "paper-9",
            "--resets",
            str(resets),
        ],
        capture_output=True,
        text=True,
    )
    lines = [ln for ln in run.stdout.splitlines() if ln.startswith(("RSS", "growth per"))]
    growth = next((float(ln.split("growth ")[1].split(" MB")[0]) for ln in lines if ln.startswith("RSS")), None)
    return "; ".join(lines) or run.stderr[-200:], growth is not None and growth < 5.0 * resets / 2000


def belief_store(steps: int) -> tuple[str, bool]:
    """One long episode of the naive motion with the perception: the largest belief store seen."""
    from selfdisc_gym.agents.policies import make_policy
    from selfdisc_gym.wrappers import SelfPerception

    import selfdisc_gym  # noqa: F401

    env = SelfPerception(gym.make("SelfDiscover-v0", scene="paper-9", max_episode_steps=steps, depth=True))
    try:
        obs, _ = env.reset(seed=0)
        policy = make_policy("naive", env, 0)
        sizes = []
        for step in range(steps):
            obs, *_ = env.step(policy(obs))
            sizes.append(len(env.stack.beliefs))
            if (step + 1) % 1000 == 0:
                print(f"    belief store: {step + 1}/{steps} steps, {sizes[-1]} ids", flush=True)
    finally:
        env.close()
    slots = int(env.observation_space["objects"].shape[0])
    late = max(sizes[len(sizes) // 2 :])
    return (
        f"{steps} steps of paper-9: at most {max(sizes)} ids held (last {sizes[-1]}, second half max {late}; "
        f"{slots} working-memory slots)",
        max(sizes) <= 10 * slots,
    )


def cases(quick: bool = False) -> list[tuple[str, str, Callable[[], tuple[str, bool]]]]:
    from selfdisc_gym.wrappers import AttentionConfig, MotionConfig, RewardConfig, TouchConfig

    nan = float("nan")
    env_args: list[tuple[str, dict[str, Any]]] = [
        ("accel_noise=nan", {"accel_noise": nan}),
        ("force_noise=nan", {"force_noise": nan}),
        ("control_hz=nan", {"control_hz": nan}),
        ("control_hz=inf", {"control_hz": float("inf")}),
        ("control_hz=1e-3", {"control_hz": 1e-3}),
        ('control_hz="30"', {"control_hz": "30"}),
        ("light_variation=nan", {"light_variation": nan}),
        ("substeps=10**6", {"substeps": 10**6}),
        ("substeps=2.7", {"substeps": 2.7}),
        ("image_size=(100000, 100000)", {"image_size": (100000, 100000)}),
    ]
    out: list[tuple[str, str, Callable[[], tuple[str, bool]]]] = [
        (
            "env",
            f"`SelfDiscoverEnv({text})`",
            functools.partial(_refused, functools.partial(_make, **kw), next(iter(kw))),
        )
        for text, kw in env_args
    ]
    pile = [_box((0.0, 0.0), name=f"box {i}") for i in range(20)]
    out += [
        (
            "spec",
            'an object spec with `shape=["box"]`',
            lambda: _refused(lambda: _reset([{**_box((0, 0)), "shape": ["box"]}]), "shape"),
        ),
        ("spec", '`reset(options="x")`', lambda: _refused(lambda: _reset(options="x"), "options")),
        ("spec", "20 boxes at one spot", lambda: _refused(lambda: _reset(pile), "overlap")),
        (
            "spec",
            "`mass` on a fixed object",
            lambda: _refused(lambda: _reset([_box((0, 0), kind="fixed", mass=1.0)]), "mass"),
        ),
        (
            "wrapper",
            "an observation without `force` at step time",
            lambda: _refused(lambda: _wrapped_step(lambda o: o.pop("force")), "force"),
        ),
        ("wrapper", "NaN force at step time", lambda: tolerated(lambda: _wrapped_step(_nan_force), "force")),
        (
            "wrapper",
            "a force array of 10 cells instead of 33",
            lambda: _refused(lambda: _wrapped_step(_short_force), "force"),
        ),
        ("config", "`MotionConfig(p_switch=2.0)`", lambda: _refused(lambda: MotionConfig(p_switch=2.0), "p_switch")),
        (
            "config",
            "`TouchConfig(force_p_max=nan)` (a NaN likelihood)",
            lambda: _refused(lambda: TouchConfig(force_p_max=nan), "force_p_max"),
        ),
        (
            "config",
            "`RewardConfig(w_self_info=inf)`",
            lambda: _refused(lambda: RewardConfig(w_self_info=float("inf")), "w_self_info"),
        ),
        (
            "config",
            "`MotionConfig(p_min=0.9, p_max=0.1)`",
            lambda: _refused(lambda: MotionConfig(p_min=0.9, p_max=0.1), "p_m"),
        ),
        (
            "config",
            "`AttentionConfig(hue_bins=1000)`",
            lambda: _refused(lambda: AttentionConfig(hue_bins=1000), "hue_bins"),
        ),
    ]
    resets, steps = (200, 600) if quick else (2000, 6000)
    out += [
        (
            "memory",
            f"{resets} resets of paper-9 (`benchmarks/reset_memory.py`): RSS under 5 MB per 2000",
            lambda: rss(resets),
        ),
        ("memory", f"the wrapper's belief store over a {steps}-step episode", lambda: belief_store(steps)),
    ]
    return out
