"""Reach-and-push options: the camera's inverse, the option plans, and pushes that move real objects."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.agents.policies.controllers import Controller, PushMemory
from selfdisc_gym.agents.policies.learned import LearnedPolicy
from selfdisc_gym.agents.policies.reach import ReachConfig, ReachOptions, camera_unproject
from selfdisc_gym.agents.training.envs import controlled

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)
from selfdisc_gym.robot import hand_tip_fk
from selfdisc_gym.scenes import TABLE_CENTER, TABLE_TOP

K = 6
#: the registered env's control period (30 Hz), for the controllers driven without an env
DT = 1.0 / 30.0


@pytest.fixture(scope="module")
def env() -> Any:
    e = gym.make("SelfDiscover-v0")
    yield e
    e.close()


def _row(u: float, v: float, w: int = 160, h: int = 120) -> np.ndarray:
    rows = np.zeros((K, 8))
    rows[0, :3] = [1.0, u / w, v / h]
    return rows


def test_unproject_inverts_the_projection_on_a_horizontal_plane(env: Any) -> None:
    env.reset(seed=0)
    camera = env.unwrapped.camera
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(0.35, 0.75, 20), rng.uniform(-0.2, 0.35, 20), rng.uniform(0.70, 0.80, 20)]
    for p, uv in zip(pts, camera.project(pts), strict=False):
        np.testing.assert_allclose(camera.unproject(uv, p[2]), p[:2], atol=1e-9)


def test_options_reject_bad_choices_and_object_tables() -> None:
    opts = ReachOptions(lambda uv, z: np.zeros(2), K, dt=DT)
    q = np.zeros(6)
    for bad in (-1, K + 1, 1.5, "a", [0, 1]):
        with pytest.raises(ValueError, match="reach option"):
            opts.begin(bad, _row(80, 60), (120, 160), q)
    with pytest.raises(ValueError, match="objects must be"):
        opts.begin(0, np.zeros((K - 1, 8)), (120, 160), q)
    with pytest.raises(ValueError, match="n_slots"):
        ReachOptions(lambda uv, z: np.zeros(2), 0, dt=DT)
    with pytest.raises(ValueError, match="push_height"):
        ReachConfig(push_height=0.2)


def test_an_empty_slot_holds_the_arm_still_for_wait_frames() -> None:
    cfg = ReachConfig(wait_frames=4)
    opts = ReachOptions(lambda uv, z: np.zeros(2), K, cfg, dt=DT)
    assert opts.done  # nothing begun
    opts.begin(3, _row(80, 60), (120, 160), np.zeros(6))  # slot 3 is empty
    actions = []
    while not opts.done:
        actions.append(opts.act({"joint_pos": np.zeros(6)}))
    assert len(actions) == 4 and not np.any(actions)


def test_push_plan_goes_through_the_target_away_from_the_shoulder_then_out_of_view() -> None:
    target = np.array([TABLE_CENTER[0], TABLE_CENTER[1] + 0.05])
    seen: list[tuple[np.ndarray, float]] = []

    def unproject(uv: np.ndarray, z: float) -> np.ndarray:
        seen.append((np.asarray(uv, dtype=float), z))
        return target

    cfg = ReachConfig()
    opts = ReachOptions(unproject, K, cfg, dt=DT)
    opts.begin(0, _row(80, 60), (120, 160), np.zeros(6))
    np.testing.assert_allclose(seen[0][0], [80.0, 60.0])  # the slot's centroid fraction back in pixels
    assert seen[0][1] == pytest.approx(TABLE_TOP + cfg.object_height)
    goals = [g for g, _, _ in opts._plan]
    low = [g for g in goals if g[2] == pytest.approx(TABLE_TOP + cfg.push_height)]
    assert len(low) == 2  # lowered at the start, pushed to the end
    start, end = low
    assert start[1] == pytest.approx(target[1] + cfg.approach) and end[1] == pytest.approx(target[1] - cfg.through)
    assert start[0] == pytest.approx(target[0]) and end[0] == pytest.approx(target[0])
    np.testing.assert_allclose(goals[-1][:3], cfg.rest)


def test_targets_are_clipped_to_the_reachable_area() -> None:
    opts = ReachOptions(lambda uv, z: np.array([5.0, -5.0]), K, dt=DT)  # a pixel far off the table
    opts.begin(0, _row(80, 60), (120, 160), np.zeros(6))
    cfg = ReachConfig()
    xy = np.array([g[:2] for g, _, _ in opts._plan[1:-1]])
    assert np.all(np.abs(xy[:, 0] - TABLE_CENTER[0]) <= 0.13 + cfg.margin + 1e-9)
    # the clipped target lies on the widened area's edge; the push starts or ends at most one stroke beyond
    assert np.all(np.abs(xy[:, 1] - TABLE_CENTER[1]) <= 0.19 + cfg.margin + max(cfg.approach, cfg.through) + 1e-9)
    assert xy[:, 1].min() == pytest.approx(TABLE_CENTER[1] - 0.19 - cfg.margin - cfg.approach)  # pushed back (+y)


def test_pushing_the_objects_pixel_moves_it_and_leaves_the_arm_out_of_view(env: Any) -> None:
    obs, info = env.reset(seed=0, options={"scene": "paper-6"})
    body = env.unwrapped.object_uids[0]
    client = env.unwrapped.world.client
    before = np.array(client.getBasePositionAndOrientation(body)[0])
    ys, xs = np.nonzero(info["seg"] == 2)  # label 2: the purple tower
    opts = ReachOptions(camera_unproject(env), K, dt=env.unwrapped.dt)
    opts.begin(0, _row(xs.mean(), ys.mean()), (120, 160), obs["joint_pos"])
    touched, frames = 0, 0
    while not opts.done:
        obs, _, _, _, info = env.step(opts.act(obs))
        touched += 2 in info["touching"]
        frames += 1
    moved = np.array(client.getBasePositionAndOrientation(body)[0]) - before
    assert touched >= 5 and frames <= ReachConfig().max_frames
    assert moved[1] < -0.04 and abs(moved[0]) < 0.04  # pushed sideways, away from the shoulder
    assert int((info["seg"] == 1).sum()) == 0  # the arm withdrawn out of the camera's view
    np.testing.assert_allclose(hand_tip_fk(obs["joint_pos"]), ReachConfig().rest, atol=0.02)


def test_the_reach_controller_wrapper_runs_one_whole_option_per_step_and_sums_the_reward() -> None:
    from selfdisc_gym.wrappers import SelfPerception

    env = controlled(SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=400)), "reach")
    assert env.action_space == gym.spaces.Discrete(K + 1)
    obs, _ = env.reset(seed=0, options={"scene": "paper-6"})
    obs, reward, terminated, truncated, info = env.step(K)  # a sweep
    assert 20 < info["option_frames"] <= ReachConfig().max_frames
    assert np.isfinite(reward) and reward == pytest.approx(info["intrinsic_reward"])  # env reward is 0
    env.close()
    with pytest.raises(ValueError, match="objects"):
        controlled(gym.make("SelfDiscover-v0"), "reach")  # not perception-wrapped


def test_push_memory_counts_pushes_per_protoobject_id_and_follows_it_to_another_slot() -> None:
    memory = PushMemory(cap=2)
    ids = np.array([7, -1, 3, -1, -1, -1])
    assert memory.swept  # before any decision, as after a sweep
    memory.record(0, ids)
    assert not memory.swept
    memory.record(1, ids)  # an empty slot: nothing to remember, and not a sweep
    assert not memory.swept
    memory.record(K, ids)  # the sweep pushes no protoobject
    assert memory.swept
    np.testing.assert_allclose(memory.features(ids), [0.5, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(memory.observation(ids)["swept"], [1.0])
    memory.record(0, ids)
    memory.record(0, ids)  # capped at 2 pushes
    moved = np.array([3, -1, -1, -1, 7, -1])  # protoobject 7 now sits in slot 4
    np.testing.assert_allclose(memory.features(moved), [0, 0, 0, 0, 1.0, 0])
    assert not memory.swept
    memory.reset()
    assert not memory.features(moved).any() and memory.swept


def test_the_reach_controller_wrapper_observes_which_protoobjects_it_pushed() -> None:
    from selfdisc_gym.wrappers import SelfPerception

    env = controlled(SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=400)), "reach")
    try:
        assert env.observation_space["pushed"].shape == (K,) and env.observation_space["swept"].shape == (1,)
        obs, _ = env.reset(seed=0, options={"scene": "paper-6"})
        assert not obs["pushed"].any() and obs["swept"][0] == 1.0
        slot = int(np.flatnonzero(obs["objects"][:, 0] > 0.5)[0])
        pushed_id = int(env.get_wrapper_attr("protoobject_ids")[slot])
        obs, *_ = env.step(slot)
        ids = env.get_wrapper_attr("protoobject_ids")
        expect = np.where(ids == pushed_id, 1.0 / 3.0, 0.0)
        assert expect.any()  # the pushed protoobject is still attended after its push
        np.testing.assert_allclose(obs["pushed"], expect, atol=1e-6)
        assert obs["swept"][0] == 0.0 and env.observation_space.contains(obs)
        obs, *_ = env.step(K)
        assert obs["swept"][0] == 1.0
        ids = env.get_wrapper_attr("protoobject_ids")  # a sweep is no push
        np.testing.assert_allclose(obs["pushed"], np.where(ids == pushed_id, 1.0 / 3.0, 0.0), atol=1e-6)
        obs, _ = env.reset(seed=1, options={"scene": "paper-6"})
        assert not obs["pushed"].any() and obs["swept"][0] == 1.0  # a new episode forgets
    finally:
        env.close()


class _CountingModel:
    """Stands in for an SB3 model: always chooses the sweep, counts its decisions."""

    action_space: gym.spaces.Discrete = gym.spaces.Discrete(K + 1)

    def __init__(self) -> None:
        self.calls = 0

    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        self.calls += 1
        return np.array(K), None


def test_learned_policy_decides_once_per_option_and_outputs_joint_velocities(env: Any) -> None:
    from selfdisc_gym.wrappers import SelfPerception

    wrapped = SelfPerception(gym.make("SelfDiscover-v0"))
    model = _CountingModel()
    options = ReachOptions(camera_unproject(wrapped), K, seed=0, dt=wrapped.get_wrapper_attr("dt"))
    assert isinstance(options, Controller)
    policy = LearnedPolicy(model, None, options)
    obs, _ = wrapped.reset(seed=0, options={"scene": "paper-6"})
    policy.reset(seed=0)
    for _ in range(60):
        action = policy(obs)
        assert action.shape == (6,) and action.dtype == np.float32
        obs, *_ = wrapped.step(action)
    assert 1 <= model.calls < 60 // 20  # a sweep lasts well over 20 frames
    wrapped.close()


@pytest.mark.slow
@pytest.mark.parametrize("net", ["mlp", "slot"])
def test_selfdisc_train_on_reach_options_saves_a_policy_that_replays_them(tmp_path: Any, net: str) -> None:
    from selfdisc_gym.agents.cli import main
    from selfdisc_gym.agents.policies import make_policy
    from selfdisc_gym.wrappers import SelfPerception

    out = tmp_path / "reach"
    code = main(
        [
            "train",
            "--action",
            "reach",
            "--policy-net",
            net,
            "--timesteps",
            "16",
            "--out",
            str(out),
            "--n-envs",
            "1",
            "--episode-steps",
            "120",
            "--eval-scenes",
            "paper-6",
            "--eval-steps",
            "120",
            "--eval-freq",
            "16",
            "--checkpoint-freq",
            "16",
            "--no-progress",
            "--hp",
            "n_steps=8",
            "--hp",
            "batch_size=8",
            "--hp",
            "n_epochs=1",
        ]
    )
    assert code == 0
    assert (out / "checkpoints" / "ppo_16_steps.zip").is_file()
    import json

    summary = json.loads((out / "train.json").read_text())
    assert summary["timesteps"] == 16 and np.isfinite(summary["intrinsic_mean"]) and summary["intrinsic_abs_mean"] > 0
    run = summary["eval"]
    assert run["total"] == 1 and run["episodes"] == 1
    env = SelfPerception(gym.make("SelfDiscover-v0", max_episode_steps=40))
    try:
        policy = make_policy(str(out / "model.zip"), env, seed=0)
        assert isinstance(policy.controller, ReachOptions)
        # the slot scorer observed its pushes and sweeps in training, so it does here too; the MLP does not
        remembers = policy.driver.memory is not None
        spaces_seen = policy.model.observation_space.spaces
        assert remembers == (net == "slot") == ("pushed" in spaces_seen) == ("swept" in spaces_seen)
        obs, _ = env.reset(seed=0, options={"scene": "paper-6"})
        policy.reset(seed=0)
        for _ in range(40):
            action = policy(obs)
            assert action.shape == (6,) and np.all(np.abs(action) <= 1.0)
            obs, *_ = env.step(action)
    finally:
        env.close()


def test_a_push_stalled_against_a_fixed_object_hops_over_it_and_goes_on(env: Any) -> None:
    obs, info = env.reset(seed=0, options={"scene": "paper-1"})  # the grey block (label 3) is fixed
    body = env.unwrapped.object_uids[1]
    client = env.unwrapped.world.client
    block = np.array(client.getBasePositionAndOrientation(body)[0])
    cfg = ReachConfig(through=0.25)  # a long push, as a sweep's
    # a push aimed just beside the block: it starts clear of it and runs into its side
    opts = ReachOptions(lambda uv, z: block[:2] + [0.0, 0.02], K, cfg, dt=DT)
    opts.begin(0, _row(80, 60), (120, 160), obs["joint_pos"])
    beyond, pressed, frames, hopped = np.inf, 0, 0, False
    while not opts.done:
        obs, _, _, _, info = env.step(opts.act(obs))
        frames += 1
        tip = hand_tip_fk(obs["joint_pos"])
        pressed += 3 in info["touching"]
        hopped |= pressed > 0 and tip[2] > TABLE_TOP + 0.1 and tip[1] < block[1] + 0.05
        if tip[2] < TABLE_TOP + 0.03:
            beyond = min(beyond, tip[1])
    assert pressed >= 1 and hopped  # it ran into the block, then lifted over it
    assert np.linalg.norm(np.array(client.getBasePositionAndOrientation(body)[0]) - block) < 1e-3  # fixed
    assert beyond < block[1] - 0.05  # and pushed on, low, past the block's far side
    assert frames < cfg.max_frames  # and the option ended on its own


def test_object_height_is_where_a_centroid_pixel_hits_the_objects_centres(env: Any) -> None:
    """ReachConfig.object_height: unprojecting each object's pixel centroid at that height lands near its
    centre (random scenes), much nearer than on the table plane itself."""
    camera = env.unwrapped.camera
    client = env.unwrapped.world.client
    errors: dict[float, list[float]] = {0.0: [], ReachConfig().object_height: []}
    for seed in range(6):
        _, info = env.reset(seed=seed, options={"scene": "random"})
        for obj, body in zip(info["objects"], env.unwrapped.object_uids, strict=False):
            ys, xs = np.nonzero(info["seg"] == obj["label"])
            if len(xs) < 20:  # hidden
                continue
            centre = np.array(client.getBasePositionAndOrientation(body)[0][:2])
            for z in errors:
                errors[z].append(
                    float(np.linalg.norm(camera.unproject((xs.mean(), ys.mean()), TABLE_TOP + z) - centre))
                )
    rms = {z: float(np.sqrt(np.mean(np.square(e)))) for z, e in errors.items()}
    assert len(errors[0.0]) >= 15
    assert rms[ReachConfig().object_height] < 0.02 < 0.03 < rms[0.0]


def _push_frames(env: Any, cfg: ReachConfig, reading: Any) -> tuple[int, int | None, np.ndarray, float]:
    """Push paper-6's tower (slot 0); ``reading(frame, moved)`` gives slot 0's P(usable) in the object
    table at each frame (frame -1: when the push begins). Returns (frames, first frame read or None, the tip at the end, the tower's travel)."""
    obs, info = env.reset(seed=0, options={"scene": "paper-6"})
    body = env.unwrapped.object_uids[0]
    client = env.unwrapped.world.client
    before = np.array(client.getBasePositionAndOrientation(body)[0])
    ys, xs = np.nonzero(info["seg"] == 2)
    rows = _row(xs.mean(), ys.mean())
    rows[0, 6] = reading(-1, 0.0)
    opts = ReachOptions(camera_unproject(env), K, cfg, dt=env.unwrapped.dt)
    opts.begin(0, rows, (120, 160), obs["joint_pos"])
    frames, moved, first = 0, 0.0, None
    while not opts.done:
        rows[0, 6] = reading(frames, moved)
        if first is None and (rows[0, 6] > 0.5 or rows[0, 6] <= cfg.reading_stayed):
            first = frames
        obs, _, _, _, info = env.step(opts.act({**obs, "objects": rows}))
        frames += 1
        moved = float(np.linalg.norm(np.array(client.getBasePositionAndOrientation(body)[0]) - before))
    return frames, first, hand_tip_fk(obs["joint_pos"]), moved


def test_end_on_reading_ends_a_push_at_the_frame_its_outcome_is_read(env: Any) -> None:
    def displaced(frame: int, moved: float) -> float:  # the perception reads it displaced once it moved 1 cm
        return 0.9 if moved > 0.01 else 0.1

    full, _, tip_full, moved_full = _push_frames(env, ReachConfig(), displaced)
    early, first, tip, moved = _push_frames(env, ReachConfig(end_on_reading=True), displaced)
    assert first is not None and early == first + 1  # the frame it is read is the option's last
    assert early <= full - 30 and moved > 0.01  # the withdrawal (~35 frames) is saved; the tower was pushed
    np.testing.assert_allclose(tip_full, ReachConfig().rest, atol=0.02)
    assert np.linalg.norm(tip - np.asarray(ReachConfig().rest)) > 0.1  # not withdrawn
    # a reading before the hand is down at the push start does not count: the option ends when it is down
    read_at_once = ReachConfig(end_on_reading=True)
    always, first_always, tip_always, _ = _push_frames(env, read_at_once, lambda f, m: 0.9 if f >= 0 else 0.1)
    assert first_always == 0 and 10 < always <= early and tip_always[2] < TABLE_TOP + 0.03
    # a stayed reading ends it too; a belief already above 0.5 when the push began reads nothing new
    stayed, _, _, _ = _push_frames(env, ReachConfig(end_on_reading=True), lambda f, m: 0.05 if f > 40 else 0.1)
    assert stayed == max(42, always)
    known, _, _, _ = _push_frames(env, ReachConfig(end_on_reading=True), lambda f, m: 0.9 if f >= 0 else 0.8)
    assert known == full
    with pytest.raises(ValueError, match="reading_stayed"):
        ReachConfig(reading_stayed=0.5)


def test_end_on_reading_is_saved_with_a_model_and_read_back_as_a_bool() -> None:
    from selfdisc_gym.agents.policies.actions import config_from, controller_config

    saved = controller_config("reach", ReachConfig(end_on_reading=True))
    assert saved is not None and saved["end_on_reading"] is True
    assert config_from("reach", saved) == ReachConfig(end_on_reading=True)
    assert config_from("reach", {}).end_on_reading is False  # a model saved before the field: off
    with pytest.raises(ValueError, match="end_on_reading must be true or false, got 1"):
        config_from("reach", {"end_on_reading": 1})
