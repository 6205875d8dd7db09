"""rl-zoo3 (agents/hyperparams/ppo.yml, `SelfDiscoverReach-v0`): the same agent as `selfdisc train`, and it runs.

The env renders the camera with the perception's overlay, passes Gymnasium's and SB3's checks and comes
back from its spec unchanged. The last test runs rl-zoo3's loop with the hyperparameters read from the
package: ``python -m rl_zoo3.train`` for a few decisions with ``--eval-freq`` and ``-tb`` (it must finish
and log episode statistics: the monitor file has rows), ``python -m rl_zoo3.enjoy`` rendering every
frame to a video, and ``python -m selfdisc_gym.agents.training.zoo record`` (rl_zoo3.record_video).
"""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.agents.training import zoo
from selfdisc_gym.agents.training.envs import SelfDiscoverFactory, policy_env
from selfdisc_gym.agents.training.settings import (
    TrainSettings,
    frames_per_action,
    hyperparams_for,
    novelty_weight,
    perception_config,
    policy_class,
    policy_keys,
    training_scenes,
)

#: the repository's root (tests/agents/training/ is three levels below it)
ROOT = Path(__file__).resolve().parents[3]
YML = ROOT / "agents" / "hyperparams" / "ppo.yml"


def _conf() -> dict[str, Any]:
    yaml = pytest.importorskip("yaml")
    conf = yaml.safe_load(YML.read_text())
    assert list(conf) == [zoo.ENV_ID]
    # the package's hyperparameters (rl-zoo3's --conf-file selfdisc_gym.agents.training.zoo) are the yml's
    assert zoo.hyperparams == conf and zoo.hyperparams is not zoo.hyperparams
    return dict(conf[zoo.ENV_ID])


def test_rl_zoo_hyperparameters_match_selfdisc_train_defaults() -> None:
    conf = _conf()
    d = TrainSettings()
    assert conf["policy"] == policy_class(TrainSettings(policy_net="mlp")) == "MultiInputPolicy"
    for name, value in hyperparams_for(d).items():  # PPO's, with the default action's overrides
        if name == "policy_kwargs":
            assert eval(conf[name], {"dict": dict}) == value  # "dict(...)", as rl-zoo3 reads it
        else:
            assert float(conf[name]) == float(value), name
    assert float(conf["n_timesteps"]) == d.timesteps and int(conf["n_envs"]) == d.n_envs
    assert conf["env_kwargs"] == {
        "episode_steps": d.episode_steps,
        "scenes": list(d.scenes),
        "reward_terms": list(d.reward_terms or ()),
        "action": d.action,
    }
    # nothing of the stack is left to rl-zoo3's env_wrapper list, which would sit on top of its Monitor
    assert "env_wrapper" not in conf


def test_registered_env_is_the_selfdisc_train_stack_step_for_step() -> None:
    """`SelfDiscoverReach-v0` with the yml's keywords equals the stack `selfdisc train` builds, bit for bit."""
    d = TrainSettings()
    kwargs: dict[str, Any] = {**_conf()["env_kwargs"], "episode_steps": 90}  # typed: make()'s keywords vary
    ours = gym.make(zoo.ENV_ID, **kwargs)
    factory = SelfDiscoverFactory(training_scenes(d), 90, perception_config(d), d.intrinsic_weight)
    repeat = frames_per_action(d.action, d.action_repeat)
    theirs = policy_env(factory(), d.action, policy_keys(d), repeat, novelty_weight(d))
    try:
        assert ours.action_space == theirs.action_space == gym.spaces.Discrete(7)  # six slots and the sweep
        assert ours.observation_space == theirs.observation_space
        a, _ = ours.reset(seed=3)
        b, _ = theirs.reset(seed=3)
        for decision in (6, 0):
            for key in b:
                np.testing.assert_array_equal(a[key], b[key], err_msg=key)
            a, ra, _, trunc_a, info_a = ours.step(decision)
            b, rb, _, trunc_b, info_b = theirs.step(decision)
            assert ra == rb and trunc_a == trunc_b and info_a["option_frames"] == info_b["option_frames"] > 0
    finally:
        ours.close()
        theirs.close()


def test_the_record_wrapper_wants_its_subcommand(capsys: pytest.CaptureFixture[str]) -> None:
    assert zoo.main([]) == 2 and zoo.main(["enjoy"]) == 2
    assert capsys.readouterr().err.count(f"usage: python -m {zoo.__name__} record") == 2
    assert zoo.main(["--help"]) == 0 and "rl_zoo3.record_video" in capsys.readouterr().out


def test_registered_env_rejects_bad_keywords_naming_them() -> None:
    with pytest.raises(ValueError, match="episode_steps"):
        zoo.make_training_env(episode_steps=0)
    with pytest.raises(ValueError, match="scenes"):
        zoo.make_training_env(scenes="paper-1")
    with pytest.raises(ValueError, match="reward_terms"):
        zoo.make_training_env(reward_terms="usable_info")


def test_registered_env_renders_the_overlay_and_writes_every_frame_to_a_video(tmp_path: Path) -> None:
    iio = pytest.importorskip("imageio.v3", reason="the [video] extra")
    video = tmp_path / "frames.gif"
    env = gym.make(zoo.ENV_ID, render_mode="rgb_array", video=str(video), episode_steps=40, action="joint")
    try:
        assert env.render_mode == "rgb_array" and env.metadata["render_modes"] == ["rgb_array", "human"]
        env.reset(seed=0)
        first: Any = env.render()
        _, _, _, _, info = env.step(env.action_space.sample())
        frame: Any = env.render()
        # camera | visual field | with top-down | protoobjects, each 320 x 240 under a caption, and the title
        assert isinstance(frame, np.ndarray) and frame.shape == (18 + 14 + 240, 4 * 320, 3) and frame.dtype == np.uint8
        assert isinstance(first, np.ndarray) and not np.array_equal(first, frame)  # the title counts the frames
        frames = 1 + info["option_frames"]  # the reset's and the decision's
    finally:
        env.close()
    written = iio.imread(video, index=None)
    assert written.shape[:3] == (frames, *frame.shape[:2])  # a GIF's palette: the pixels are OverlayRender's test's
    with pytest.raises(ValueError, match="render_mode: 'human' .*expected video=PATH"):
        zoo.make_training_env(render_mode="human")
    with pytest.raises(ValueError, match="render_mode: expected None or one of"):
        zoo.make_training_env(render_mode="ansi")
    with pytest.raises(ValueError, match=r"video: expected a file name ending in \.mp4 or \.gif, got 'v\.avi'"):
        zoo.make_training_env(video="v.avi")


def test_every_wrapper_of_the_package_records_its_constructor_arguments() -> None:
    """So that a spec names every wrapper with its keywords, and ``gym.make(spec)`` can rebuild it."""
    import importlib
    import inspect
    import pkgutil

    names = set()
    for top in ("selfdisc_gym", "selfdisc_gym.wrappers", "selfdisc_gym.agents"):  # three source folders
        names |= {m.name for m in pkgutil.walk_packages(importlib.import_module(top).__path__, top + ".")}
    wrappers = [
        cls
        for name in sorted(names - {"selfdisc_gym.__main__"})
        for _, cls in inspect.getmembers(importlib.import_module(name), inspect.isclass)
        if cls.__module__ == name and issubclass(cls, gym.Wrapper)
    ]
    assert {"SceneSampler", "DiscoveryLog", "ControllerAction", "PolicyObservation"} <= {c.__name__ for c in wrappers}
    assert [c.__name__ for c in wrappers if not issubclass(c, gym.utils.RecordConstructorArgs)] == []


def _registered() -> dict[str, dict[str, Any]]:
    """Every env this package registers, with keywords that keep its episodes short."""
    ours = {name for name, spec in gym.registry.items() if str(spec.entry_point).startswith("selfdisc_gym")}
    kwargs: dict[str, dict[str, Any]] = {"SelfDiscover-v0": {"max_episode_steps": 5}, zoo.ENV_ID: {"episode_steps": 60}}
    assert ours == set(kwargs)
    return kwargs


@pytest.mark.parametrize("env_id", sorted(_registered()))
def test_every_registered_env_comes_back_from_its_spec_with_its_frame_limit(env_id: str) -> None:
    env = gym.make(env_id, **_registered()[env_id], render_mode="rgb_array")
    spec = env.spec
    assert spec is not None
    again = gym.make(spec)
    try:
        assert again.spec == spec and str(again) == str(env)  # the same wrappers, none added outside
        if env_id == zoo.ENV_ID:  # the limit is on frames, inside; none counts decisions
            assert spec.max_episode_steps is None and spec.additional_wrappers[0].name == "FrameLimit"
            assert spec.additional_wrappers[0].kwargs == {"max_episode_steps": 60}
        a, _ = env.reset(seed=2)
        b, _ = again.reset(seed=2)
        action = env.action_space.sample()
        step_a, step_b = env.step(action), again.step(action)
        for key in a:
            assert np.array_equal(a[key], b[key]) and np.array_equal(step_a[0][key], step_b[0][key]), key
        assert np.array_equal(np.asarray(env.render()), np.asarray(again.render()))
    finally:
        env.close()
        again.close()


#: The warnings the checkers give on this stack that the project cannot avoid: Gymnasium's, on any env made
#: with wrappers (``gym.make`` adds its own); SB3's, on the policy observation's (K, 8) object table and
#: (1, Gh, Gw) self map, which `SlotPolicy` and the shipped models read in those shapes (SB3's
#: MultiInputPolicy flattens them itself; a float map is not taken for an image).
UNAVOIDABLE = (
    "is different from the unwrapped version",
    "Your observation objects has an unconventional shape",
    "your observation self_map is an image but its `dtype` is (float32)",
    "your observation space self_map is an image but the upper and lower bounds",
    "The minimal resolution for an image is 36x36",
)


def test_gymnasium_and_sb3_check_env_pass_on_the_training_stack_with_its_render() -> None:
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    # one frame per decision keeps the checks' steps cheap; the stack's wrappers are the reach agent's
    env = gym.make(zoo.ENV_ID, episode_steps=30, action="joint", render_mode="rgb_array")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env)  # render check included: rebuilt from the spec in every advertised mode
            sb3_check_env(env, warn=True)
    finally:
        env.close()
    left = [str(w.message) for w in caught if not any(known in str(w.message) for known in UNAVOIDABLE)]
    assert left == []


def _zoo(module: str, *args: str, cwd: Path) -> str:
    """``python -m module`` of rl-zoo3 on the env (``--gym-packages`` registers it, or the record wrapper)."""
    command = ["record"] if module == zoo.__name__ else ["--gym-packages", zoo.__name__]
    cmd = [sys.executable, "-m", module, *command, "--algo", "ppo", "--env", zoo.ENV_ID, *args]
    env = dict(os.environ, PYTHONWARNINGS="ignore")
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-4000:]
    return done.stdout


def test_rl_zoo3_trains_with_evaluation_logs_episodes_and_replays(tmp_path: Path) -> None:
    pytest.importorskip("rl_zoo3", reason="the [zoo] extra")
    logs, tb = tmp_path / "logs", tmp_path / "tb"
    out = _zoo(
        "rl_zoo3.train",
        *("--conf-file", zoo.__name__, "--vec-env", "dummy", "--seed", "0", "-n", "8", "-f", str(logs)),
        *("--eval-freq", "4", "--eval-episodes", "1", "--verbose", "1", "--log-interval", "1", "-tb", str(tb)),
        *("--hyperparams", "n_envs:1", "n_steps:4", "batch_size:4", "n_epochs:1"),
        *("--env-kwargs", "episode_steps:60"),  # two decisions or less per episode
        cwd=tmp_path,
    )
    run = logs / "ppo" / f"{zoo.ENV_ID}_1"
    assert "ep_rew_mean" in out and "Eval num_timesteps=8" in out
    assert list(tb.glob(f"{zoo.ENV_ID}/PPO_1/events.out.tfevents.*"))
    with open(run / "0.monitor.csv") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    # every decision is counted once, in finished episodes of at most 60 frames' worth of decisions
    assert len(rows) >= 3 and all(1 <= int(r["l"]) <= 60 for r in rows)  # 8 decisions, 2 or less an episode
    assert sum(int(r["l"]) for r in rows) <= 8
    assert np.isfinite([float(r["r"]) for r in rows]).all()
    with np.load(run / "evaluations.npz") as ev:
        assert list(ev["timesteps"]) == [4, 8]
    assert (run / f"{zoo.ENV_ID}.zip").stat().st_size > 10_000

    # enjoy renders (render_mode "human"): every frame's overlay goes to the video, no display needed
    video = tmp_path / "enjoy.mp4"
    replay = _zoo(
        "rl_zoo3.enjoy",
        "-f",
        str(logs),
        "--exp-id",
        "1",
        "-n",
        "2",
        "--env-kwargs",
        f"video:{str(video)!r}",
        cwd=tmp_path,
    )
    assert "Loading" in replay and "Episode Reward" in replay
    from selfdisc_gym.agents.pictures.video import probe

    assert probe(str(video)) == {"codec": "h264", "pixel_format": "yuv420p", "width": 1280, "height": 272}

    # rl_zoo3.record_video has no --gym-packages: the package's wrapper registers the env first
    _zoo(zoo.__name__, "-f", str(logs), "--exp-id", "1", "-n", "2", "-o", str(tmp_path / "videos"), cwd=tmp_path)
    (recorded,) = (tmp_path / "videos").glob("*.mp4")
    assert probe(str(recorded))["width"] == 1280
