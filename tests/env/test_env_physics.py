"""SelfDiscover-v0 physics with numbers: skin accelerometers, force, proximity, pushes, camera geometry."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest

from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.robot import SHOULDER, hand_down_ik, hand_tip_fk
from selfdisc_gym.scenes import TABLE_TOP, table_to_world

G = 9.81
TIP = 32  # the hand's tip cell; its normal points along the hand (down when the hand points down)
STILL = np.zeros(6, np.float32)


def _box(xy: tuple[float, float], kind: str = "movable", **extra: object) -> dict:
    return {
        "shape": "box",
        "size": [0.03, 0.03, 0.04],
        "rgba": [0.9, 0.1, 0.1, 1],
        "xy": list(xy),
        "kind": kind,
        **extra,
    }


@pytest.fixture(scope="module")
def clean() -> Iterator[SelfDiscoverEnv]:
    """An env without sensor or image noise, for exact numbers."""
    e = SelfDiscoverEnv(accel_noise=0, force_noise=0, proximity_noise=0, image_noise=0, light_variation=0)
    yield e
    e.close()


def _place(env: SelfDiscoverEnv, q: np.ndarray, settle: int = 3) -> tuple[dict, dict]:
    """Put the arm at ``q`` at rest (right after a reset, a scripted start) and let it settle."""
    assert env.robot is not None
    env.robot.reset(q)
    for _ in range(settle):
        obs, _, _, _, info = env.step(STILL)
    return obs, info


def _beside(xy: tuple[float, float], pan_offset: float, height: float = 0.02) -> np.ndarray:
    """Hand pointing down beside a table point, ``pan_offset`` rad of shoulder pan away from it."""
    wx, wy = table_to_world(xy)
    d = np.array([wx, wy]) - SHOULDER[:2]
    r, th = np.hypot(*d), np.arctan2(d[1], d[0]) + pan_offset
    return hand_down_ik(SHOULDER[0] + r * np.cos(th), SHOULDER[1] + r * np.sin(th), TABLE_TOP + height)


def _pan(env: SelfDiscoverEnv, speed: float, steps: int) -> list[tuple[dict, dict]]:
    a = np.zeros(6, np.float32)
    a[0] = speed
    return [env.step(a)[0::4] for _ in range(steps)]


# ---------------------------------------------------------------- accelerometers
def test_still_arm_reads_gravity_in_every_cell(clean: SelfDiscoverEnv) -> None:
    clean.reset(seed=0, options={"scene": "paper-2"})
    obs, _ = _place(clean, hand_down_ik(0.5, 0.1, 0.9), settle=15)
    norms = np.linalg.norm(obs["accel"], axis=1)
    assert np.allclose(norms, G, atol=0.01), norms
    # the tip cell's normal points down: the specific force (up) reads -g along it
    assert obs["accel"][TIP][2] == pytest.approx(-G, abs=0.01)
    assert np.abs(obs["accel"][TIP][:2]).max() < 0.01


def test_default_skin_noise_is_gaussian_of_the_stated_level() -> None:
    env = SelfDiscoverEnv(scene="paper-2")
    try:
        env.reset(seed=0)
        _place(env, hand_down_ik(0.5, 0.1, 0.9), settle=10)
        acc = np.array([env.step(STILL)[0]["accel"] for _ in range(20)])
    finally:
        env.close()
    assert env.skin_config.accel_noise > 0 and env.skin_config.force_noise > 0 and env.skin_config.proximity_noise > 0
    std = (acc - acc.mean(axis=0)).std()
    assert std == pytest.approx(env.skin_config.accel_noise, rel=0.15)
    assert np.linalg.norm(acc, axis=2).mean() == pytest.approx(G, abs=0.02)


def test_rotating_arm_adds_the_centripetal_acceleration(clean: SelfDiscoverEnv) -> None:
    clean.reset(seed=0, options={"scene": [_box((0.1, -0.2), "fixed")]})
    _place(clean, hand_down_ik(0.5, 0.1, 0.9))
    obs, _ = _pan(clean, -0.8, 25)[-1]  # constant pan speed after the start-up
    w = float(obs["joint_vel"][0])
    tip = hand_tip_fk(obs["joint_pos"].astype(float))
    r = float(np.hypot(*(tip[:2] - SHOULDER[:2])))
    assert w == pytest.approx(-0.8 * 1.5, abs=0.01)
    expected = np.hypot(G, w * w * r)  # gravity up plus w^2 r towards the pan axis
    assert np.linalg.norm(obs["accel"][TIP]) == pytest.approx(expected, abs=0.005)
    assert expected - G > 0.02  # ... which a still arm does not show


def test_moving_arm_readings_change(clean: SelfDiscoverEnv) -> None:
    clean.reset(seed=0, options={"scene": "paper-2"})
    still, _ = _place(clean, hand_down_ik(0.45, 0.15, 0.9), settle=5)
    a = np.array([0.0, -0.6, 0.6, 0.0, 0.0, 0.0], np.float32)
    moving, info = clean.step(a)[0::4]
    assert info["arm_moving"]
    change = np.linalg.norm(moving["accel"] - still["accel"], axis=1)
    assert change[12:].max() > 1.0  # forearm and hand feel the start-up
    for _ in range(10):
        obs, _, _, _, info = clean.step(STILL)
    assert not info["arm_moving"]
    assert np.allclose(np.linalg.norm(obs["accel"], axis=1), G, atol=0.05)


# ---------------------------------------------------------------- force and proximity
def _cells_world(env: SelfDiscoverEnv) -> tuple[np.ndarray, np.ndarray]:
    """World position and outward normal of every skin cell now (from the skin's own geometry)."""
    c, skin = env.world.client, env.skin
    assert env.robot is not None
    states = c.getLinkStates(env.robot.uid, skin.link_ids.tolist(), computeForwardKinematics=1)
    pos = np.array([s[4] for s in states])
    rot = np.array([c.getMatrixFromQuaternion(s[5]) for s in states]).reshape(-1, 3, 3)
    start, end = skin.ray_endpoints(pos, rot)
    normal = (end - start) / np.linalg.norm(end - start, axis=1, keepdims=True)
    return skin.cell_positions(pos, rot), normal


def test_scripted_push_touches_only_the_cells_facing_the_object(clean: SelfDiscoverEnv) -> None:
    _, info = clean.reset(seed=0, options={"scene": [_box((0.0, 0.0), mass=0.3)]})
    start = np.array(info["objects"][0]["xyz"])
    _place(clean, _beside((0.0, 0.0), -0.3))
    pushes = []
    a = np.zeros(6, np.float32)
    a[0] = 0.4  # panning left: the hand's side leads into the box
    for _ in range(30):
        obs, _, _, _, info = clean.step(a)
        if not info["touching"]:
            continue
        assert info["touching"] == [2]
        pressed = np.flatnonzero(obs["force"] > 0)
        assert 1 <= len(pressed) <= 4
        assert np.all(obs["proximity"][pressed] == 1.0)  # proximity 1 on contact
        others = np.setdiff1d(np.arange(clean.n_cells), pressed)
        assert np.all(obs["force"][others] == 0.0)  # ... and no force anywhere else
        cell_pos, normal = _cells_world(clean)
        box = np.array(info["objects"][0]["xyz"])
        assert np.all(np.einsum("ij,ij->i", normal[pressed], box - cell_pos[pressed]) > 0)  # facing the box
        assert set(pressed.tolist()) <= set(range(24, 33))  # on the hand
        assert np.all(obs["proximity"][:12] == 0.0)  # the upper arm, high above, sees nothing in range
        pushes.append(obs["force"].sum())
    assert len(pushes) >= 15
    # pushing the box at a steady speed takes its sliding friction: (0.8 * 0.6) * 0.3 kg * g = 1.41 N
    assert np.median(pushes[1:11]) == pytest.approx(0.48 * 0.3 * G, rel=0.2)
    moved = np.linalg.norm(np.array(info["objects"][0]["xyz"]) - start)
    assert moved > 0.1 and info["objects"][0]["moved"]


def test_proximity_rises_as_the_hand_approaches_the_table(clean: SelfDiscoverEnv) -> None:
    clean.reset(seed=0, options={"scene": [_box((0.12, -0.18), "fixed")]})
    readings = []
    heights = [0.07, 0.045, 0.035, 0.025, 0.015, 0.005]
    for h in heights:
        obs, _ = _place(clean, hand_down_ik(0.5, 0.12, TABLE_TOP + h), settle=2)
        readings.append(float(obs["proximity"][TIP]))
    assert readings[0] == 0.0  # out of range (5 cm)
    assert np.all(np.diff(readings) > 0.1)
    expected = [1.0 - h / 0.05 for h in heights[1:]]
    assert np.allclose(readings[1:], expected, atol=0.03), readings


# ---------------------------------------------------------------- objects
def test_fixed_object_does_not_move_when_pushed(clean: SelfDiscoverEnv) -> None:
    _, info = clean.reset(seed=0, options={"scene": [_box((0.0, 0.0), "fixed")]})
    start = np.array(info["objects"][0]["xyz"])
    _place(clean, _beside((0.0, 0.0), -0.3))
    steps = _pan(clean, 0.4, 30)
    pressing = [o for o, i in steps if 2 in i["touching"]]
    assert len(pressing) >= 10
    assert np.median([o["force"].max() for o in pressing]) > 5.0  # the arm presses on it, hard
    _, info = steps[-1]
    assert np.linalg.norm(np.array(info["objects"][0]["xyz"]) - start) < 1e-4
    assert not info["objects"][0]["moved"] and not info["objects"][0]["usable"]


def test_chain_push_of_paper_8_moves_the_untouched_second_box(clean: SelfDiscoverEnv) -> None:
    _, info = clean.reset(seed=0, options={"scene": "paper-8"})
    red, green = (np.array(o["xyz"]) for o in info["objects"])
    # from the far side of the red box, pan right (towards the green one)
    red_xy = (red[0] - table_to_world((0, 0))[0], red[1] - table_to_world((0, 0))[1])
    _place(clean, _beside(red_xy, 0.25))
    steps = _pan(clean, -0.3, 45)
    assert any(i["touching"] == [2] for _, i in steps)
    assert all(3 not in i["touching"] for _, i in steps)  # the robot never touches the green box
    _, info = steps[-1]
    assert np.linalg.norm(np.array(info["objects"][1]["xyz"]) - green) > 0.01  # ... yet it moved


def test_sticker_is_flat_cannot_be_pushed_and_looks_like_the_box(clean: SelfDiscoverEnv) -> None:
    cube = {"shape": "box", "size": [0.035, 0.035, 0.035], "rgba": [0.9, 0.45, 0.1, 1], "xy": [0.0, -0.05]}
    _, info_real = clean.reset(seed=0, options={"scene": [{**cube, "kind": "fixed"}]})
    real_mask = info_real["seg"] == 2
    _, info = clean.reset(seed=0, options={"scene": [{**cube, "kind": "sticker"}]})
    sticker_mask = info["seg"] == 2
    # from the head camera the print covers the pixels of the real cube
    iou = (real_mask & sticker_mask).sum() / (real_mask | sticker_mask).sum()
    assert real_mask.sum() > 100 and iou > 0.8, iou
    c = clean.world.client
    lo, hi = c.getAABB(clean.object_uids[0])
    assert hi[2] - TABLE_TOP < 0.002  # flat: at most 2 mm above the table
    start = np.array(info["objects"][0]["xyz"])
    _place(clean, _beside((0.0, -0.05), -0.3, height=0.004))
    steps = _pan(clean, 0.4, 30)  # the hand sweeps across it, 4 mm above the table
    assert all(2 not in i["touching"] for _, i in steps)
    _place(clean, _beside((0.0, -0.05), 0.0, height=-0.01))  # now press the hand onto it
    obs, info = clean.step(STILL)[0::4]
    assert 2 in info["touching"]
    assert np.linalg.norm(np.array(info["objects"][0]["xyz"]) - start) < 1e-4
    assert info["objects"][0]["kind"] == "sticker" and not info["objects"][0]["usable"]


def test_illusion_scene_has_a_sticker_and_a_pushable_truck(clean: SelfDiscoverEnv) -> None:
    _, info = clean.reset(seed=0, options={"scene": "illusion"})
    kinds = {o["name"]: (o["kind"], o["shape"], o["usable"]) for o in info["objects"]}
    assert kinds == {"sticker": ("sticker", "box", False), "truck": ("movable", "truck", True)}
    truck = next(o for o in info["objects"] if o["name"] == "truck")
    assert truck["label"] in np.unique(info["seg"])
    start = np.array(truck["xyz"])
    txy = (start[0] - table_to_world((0, 0))[0], start[1] - table_to_world((0, 0))[1])
    _place(clean, _beside(txy, -0.3))
    steps = _pan(clean, 0.4, 30)
    assert any(truck["label"] in i["touching"] for _, i in steps)
    moved = np.array(next(o for o in steps[-1][1]["objects"] if o["name"] == "truck")["xyz"]) - start
    assert np.linalg.norm(moved) > 0.01


# ---------------------------------------------------------------- camera
def test_seg_labels_match_objects_and_label_1_covers_the_robot(clean: SelfDiscoverEnv) -> None:
    obs, info = clean.reset(seed=0, options={"scene": "paper-9"})
    obs, info = _place(clean, hand_down_ik(0.5, 0.05, 0.8))
    labels = {o["label"] for o in info["objects"]}
    assert set(np.unique(info["seg"]).tolist()) == {0, 1} | labels
    robot = info["seg"] == 1
    assert clean.robot is not None
    c, uid = clean.world.client, clean.robot.uid
    for link in range(-1, c.getNumJoints(uid)):
        c.changeVisualShape(uid, link, rgbaColor=[0, 0, 0, 0])
    without, _ = clean.camera.render_raw()
    changed = np.any(without != obs["image"], axis=2)
    iou = (changed & robot).sum() / (changed | robot).sum()
    assert robot.sum() > 500 and iou > 0.97, iou


def test_ee_uv_lands_on_the_robot_and_the_arm_enters_from_the_bottom_left(clean: SelfDiscoverEnv) -> None:
    from selfdisc_gym.agents.policies.naive import NaiveMotion

    obs, _ = clean.reset(seed=1, options={"scene": "paper-1"})
    policy = NaiveMotion(seed=1, dt=clean.dt)
    h, w = obs["image"].shape[:2]
    in_view = on_robot = corner = 0
    for _ in range(150):
        obs, _, _, _, info = clean.step(policy(obs))
        u, v = obs["ee_uv"]
        seg = info["seg"]
        if 1 <= u < w - 1 and 1 <= v < h - 1:
            in_view += 1
            on_robot += bool((seg[int(v) - 1 : int(v) + 2, int(u) - 1 : int(u) + 2] == 1).any())
        left, bottom = np.flatnonzero(seg[:, 0] == 1), np.flatnonzero(seg[-1, :] == 1)
        corner += bool((left > h / 2).any() or (bottom < w / 2).any())
    assert in_view > 100
    assert on_robot >= 0.95 * in_view
    assert corner == 150  # the arm reaches into the image across its bottom-left border


def test_ee_uv_matches_the_kinematics_through_the_camera_matrices(clean: SelfDiscoverEnv) -> None:
    clean.reset(seed=0, options={"scene": "paper-2"})
    q = hand_down_ik(0.55, 0.1, 0.76)
    obs, _ = _place(clean, q)
    tip = hand_tip_fk(obs["joint_pos"].astype(float))
    uv = clean.camera.project(tip[None])[0]
    assert np.allclose(obs["ee_uv"], uv, atol=0.5)
    assert 0 <= uv[0] < 160 and 0 <= uv[1] < 120


def test_image_noise_and_light_variation_are_on_by_default() -> None:
    env = SelfDiscoverEnv(scene="paper-2")
    try:
        o1, _ = env.reset(seed=0)
        assert env.camera.background is not None
        bg1 = env.camera.background.astype(float).mean()
        frames = [env.step(STILL)[0]["image"].astype(float) for _ in range(12)]
        env.reset(seed=1)
        assert env.camera.background is not None
        bg2 = env.camera.background.astype(float).mean()
    finally:
        env.close()
    diff = frames[-1] - frames[-2]  # the arm is still by now: the difference is the noise
    assert diff.std() == pytest.approx(np.sqrt(2) * 2.0, rel=0.25)
    assert abs(bg1 - bg2) > 0.5  # another seed, another light


def test_arm_uv_is_the_arm_chain_through_the_camera_and_ends_at_ee_uv(clean: SelfDiscoverEnv) -> None:
    from selfdisc_gym.agents.policies.naive import NaiveMotion

    obs, _ = clean.reset(seed=2, options={"scene": "paper-4"})
    policy = NaiveMotion(seed=2, dt=clean.dt)
    h, w = obs["image"].shape[:2]
    near, checked = 0, 0
    for _ in range(120):
        obs, _, _, _, info = clean.step(policy(obs))
        arm = obs["arm_uv"]
        assert arm.shape == (4, 2) and arm.dtype == np.float32
        np.testing.assert_array_equal(arm[-1], obs["ee_uv"])
        # the forearm's middle (elbow to wrist) is on the robot whenever it is in view
        u, v = (arm[1] + arm[2]) / 2
        if 2 <= u < w - 2 and 2 <= v < h - 2:
            checked += 1
            near += bool((info["seg"][int(v) - 2 : int(v) + 3, int(u) - 2 : int(u) + 3] == 1).any())
    assert checked > 30 and near >= 0.9 * checked, (near, checked)
