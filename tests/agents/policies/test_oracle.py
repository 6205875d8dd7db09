"""The oracle explorer: every object touched, the arm out of view after each push, still at the end, deterministic."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from selfdisc_gym.agents.policies import make_policy
from selfdisc_gym.agents.policies.controllers import Controller, control_period
from selfdisc_gym.agents.policies.oracle import (
    HOLD,
    OracleConfig,
    OracleExplorer,
    OraclePushes,
    Push,
    arm_gap,
    plan_push,
    reads_ground_truth,
)
from selfdisc_gym.agents.policies.reach import RandomReach

import selfdisc_gym  # noqa: F401  (registers SelfDiscover-v0)
from selfdisc_gym.scenes import scene_specs

#: suite scenes: a chain of two boxes, a cylinder, a box sticker and a truck; a disc sticker, a cylinder and
#: a fixed block (procedural.py)
SCENES = ("proc-val-0", "proc-val-3")
SCENE = SCENES[0]
STEPS = 900


@pytest.fixture(scope="module")
def env() -> Any:
    e = gym.make("SelfDiscover-v0")
    yield e
    e.close()


def _episode(env: Any, scene: Any, seed: int) -> dict[str, Any]:
    """The oracle on the raw env (it needs no perception): actions, contacts, robot pixels, its pushes."""
    obs, info = env.reset(seed=seed, options={"scene": scene})
    start_xy = {int(o["label"]): np.asarray(o["xyz"][:2], float) for o in info["objects"]}
    policy = make_policy("oracle", env, seed)
    assert isinstance(policy, OracleExplorer)
    policy.reset(seed)
    policy.observe_ground_truth(info)
    actions, touching, arm_pixels, joint_vel = [], [], [], []
    for _ in range(STEPS):
        action = policy(obs)
        obs, _r, terminated, truncated, info = env.step(action)
        policy.observe_ground_truth(info)
        actions.append(action)
        touching.append(set(info["touching"]))
        arm_pixels.append(int((info["seg"] == 1).sum()))
        joint_vel.append(np.abs(obs["joint_vel"]).max())
        assert not terminated
    return {
        "actions": np.array(actions),
        "touching": touching,
        "arm_pixels": np.array(arm_pixels),
        "joint_vel": np.array(joint_vel),
        "pushes": list(policy.pushes),
        "labels": [int(o["label"]) for o in info["objects"]],
        "kinds": {o["kind"] for o in info["objects"]},
        "moved": {
            int(o["label"]): float(np.hypot(*(np.asarray(o["xyz"][:2]) - start_xy[int(o["label"])])))
            for o in info["objects"]
            if o["kind"] == "movable"
        },  # fmt: skip
    }


@pytest.fixture(scope="module", params=SCENES)
def run(env: Any, request: pytest.FixtureRequest) -> dict[str, Any]:
    return {**_episode(env, request.param, seed=3), "scene": request.param}


def test_the_scenes_hold_every_kind_of_object() -> None:
    specs = [s for name in SCENES for s in scene_specs(name)]
    assert {s["kind"] for s in specs} == {"movable", "fixed", "sticker"}
    assert {s["shape"] for s in specs} == {"box", "cylinder", "truck"}
    assert any("chain" in s["name"] for s in specs)


def test_every_object_is_touched_within_the_episode(run: dict[str, Any]) -> None:
    touched = set().union(*run["touching"])
    assert touched >= set(run["labels"]), f"never touched: {sorted(set(run['labels']) - touched)}"
    assert {label for label, _ in run["pushes"]} == set(run["labels"])


def test_every_movable_object_is_pushed_until_it_moved(run: dict[str, Any]) -> None:
    """A push that only grazes a movable object is followed by another one (OracleConfig.min_moved)."""
    config = OracleConfig()
    pushes = [label for label, _ in run["pushes"]]
    for label, moved in run["moved"].items():
        assert 1 <= pushes.count(label) <= config.attempts
        assert moved >= config.min_moved or pushes.count(label) == config.attempts, (label, moved)


def test_each_push_is_followed_by_a_frame_without_the_arm(run: dict[str, Any]) -> None:
    starts = [step for _, step in run["pushes"]]
    for a, b in zip(starts, [*starts[1:], STEPS], strict=True):
        # run["arm_pixels"][k] is the frame after action k + 1 (steps count from 1)
        assert (run["arm_pixels"][a : b - 1] == 0).any(), f"the arm stayed in view between steps {a} and {b}"


def test_the_arm_rests_out_of_view_and_still_when_all_are_done(run: dict[str, Any]) -> None:
    last = run["pushes"][-1][1]
    assert last < STEPS - 200, "the pushes took the whole episode"
    tail = slice(STEPS - 60, STEPS)
    assert (run["arm_pixels"][tail] == 0).all()
    assert (np.abs(run["actions"][tail]) == 0).all()
    assert run["joint_vel"][tail].max() < 0.05


def test_pushes_go_near_to_far_from_the_resting_hand(env: Any) -> None:
    _obs, info = env.reset(seed=0, options={"scene": SCENE})
    policy = OracleExplorer(dt=control_period(env))
    policy.observe_ground_truth(info)
    rest = np.array(policy.config.reach.rest[:2])
    dist = {int(o["label"]): float(np.hypot(*(np.array(o["xyz"][:2]) - rest))) for o in info["objects"]}
    assert policy._order == sorted(dist, key=dist.__getitem__)


def test_the_same_seed_gives_the_same_episode_bit_for_bit(env: Any, run: dict[str, Any]) -> None:
    again = _episode(env, run["scene"], seed=3)
    assert np.array_equal(again["actions"], run["actions"])
    assert again["pushes"] == run["pushes"]


def test_ground_truth_is_handed_only_to_policies_that_declare_it(env: Any) -> None:
    env.reset(seed=0)
    oracle = make_policy("oracle", env, 0)
    reach = RandomReach(lambda uv, z: np.zeros(2), 4, seed=0, dt=control_period(env))
    assert reads_ground_truth(oracle) and not reads_ground_truth(reach)
    assert isinstance(oracle.controller, Controller)
    with pytest.raises(ValueError, match="call observe_ground_truth"):
        OracleExplorer(dt=1 / 30)({"joint_pos": np.zeros(6, np.float32)})
    with pytest.raises(ValueError, match=r"info\['objects'\] must be"):
        OracleExplorer(dt=1 / 30).observe_ground_truth({"objects": [{"label": 2, "xyz": [0, 0, 0]}]})


def test_a_push_and_a_hold_are_the_decisions() -> None:
    pushes = OraclePushes(dt=1 / 30)
    obs = {"joint_pos": np.zeros(6, np.float32)}
    assert pushes.start(HOLD, obs) == HOLD and not pushes.done
    for _ in range(pushes.oracle.hold_frames):
        assert not np.any(pushes.act(obs))
    assert pushes.done
    push = Push((0.5, 0.2), (0.5, 0.1), 0.015)
    assert pushes.start(push, obs) is push and not pushes.done
    with pytest.raises(ValueError, match="a decision must be a Push or 'hold'"):
        pushes.start(3, obs)


#: proc-train-89's blue ball and the tall post between it and the shoulder (world x, y; at the reset)
BALL: dict[str, Any] = {"label": 5, "kind": "movable", "shape": "sphere", "size": [0.032], "xyz": [0.590, 0.059, 0.732]}
POST: dict[str, Any] = {
    "label": 6,
    "kind": "fixed",
    "shape": "cylinder",
    "size": [0.021, 0.114],
    "xyz": [0.405, 0.182, 0.757],
}


def test_the_arm_gap_is_negative_only_where_a_link_passes_through_an_obstacle() -> None:
    """The forearm runs from the shoulder's side to above the tip: a post on that line is hit, one aside is not."""
    height = OracleConfig().reach.push_height
    assert arm_gap((0.59, 0.162), height, [POST]) < 0  # the post lies under the forearm
    assert arm_gap((0.59, -0.043), height, [POST]) > 0.02
    assert arm_gap((0.59, 0.162), height, [{**POST, "xyz": [0.405, -0.25, 0.757]}]) > 0.1
    assert arm_gap((0.59, 0.162), height, []) == np.inf


def test_a_push_whose_forearm_would_rest_on_a_post_goes_the_other_way() -> None:
    """proc-train-89: the ball's usual push (-y, from its +y side) lowers the forearm onto the post, so it is
    pushed towards +y; without the post it is pushed the usual way."""
    config = OracleConfig()
    alone = plan_push(BALL, [BALL], config)
    assert alone.start[1] > alone.end[1] > BALL["xyz"][1]  # the usual way: from the +y side towards -y
    assert arm_gap(alone.start, alone.height, [POST]) < 0
    push = plan_push(BALL, [BALL, POST], config)
    assert push.start[1] < push.end[1] < BALL["xyz"][1] and push.start[0] == push.end[0] == BALL["xyz"][0]
    assert min(arm_gap(push.start, push.height, [POST]), arm_gap(push.end, push.height, [POST])) > 0
    # a movable neighbour in the same place gives way: it does not turn the push
    assert plan_push(BALL, [BALL, {**POST, "kind": "movable"}], config) == alone


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("shift", 0.0, r"OracleConfig.shift: expected > 0 m, got 0.0"),
        ("clearance", -0.01, r"OracleConfig.clearance: expected > 0 m"),
        ("rub_height", 0.02, r"OracleConfig.rub_height: expected 0 <= rub_height < reach.push_height"),
        ("attempts", 0, r"OracleConfig.attempts: expected an integer >= 1"),
        ("settle_frames", -1, r"OracleConfig.settle_frames"),
    ],
)
def test_bad_config_is_refused_naming_the_field(field: str, value: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        OracleConfig(**{field: value})
