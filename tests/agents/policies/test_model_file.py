"""Loading a model never runs code from the file; the shipped model loads and acts as before.

The hostile zips are built from the shipped model by ``scripts/hostile_inputs.py``: a pickled payload
added to ``data``, and one hidden inside the genuine ``observation_space`` entry. Each payload would
create a marker file; Stable-Baselines3's own loader is run once on each to prove the payload is live.
"""

from __future__ import annotations

import base64
import importlib.util
import json
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import torch
from selfdisc_gym.agents import cli
from selfdisc_gym.agents.evaluation.evaluate import make_env
from selfdisc_gym.agents.policies import SHIPPED as SHIPPED_NAMES
from selfdisc_gym.agents.policies import make_policy, shipped_model
from selfdisc_gym.agents.policies.learned import load_policy
from selfdisc_gym.agents.policies.model_file import class_reference, read_model_file

_SCRIPT = Path(__file__).resolve().parents[3] / "scripts" / "hostile_inputs.py"


def _hostile() -> Any:
    spec = importlib.util.spec_from_file_location("hostile_inputs", _SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


hostile = _hostile()
SHIPPED = Path(shipped_model("ppo-reach"))


@pytest.fixture(scope="module")
def env() -> Any:
    e = make_env(50)
    yield e
    e.close()


def test_payloads_are_live_under_sb3_load(tmp_path: Path) -> None:
    """Sanity: SB3's load runs both payloads (so the tests below would notice if ours did)."""
    from stable_baselines3.common.save_util import load_from_zip_file

    for build in (hostile.model_with_extra_entry, hostile.model_with_hidden_payload):
        marker = tmp_path / f"{build.__name__}.ran"
        load_from_zip_file(build(SHIPPED, tmp_path / f"{build.__name__}.zip", marker), device="cpu")
        assert marker.exists(), build.__name__


def test_load_policy_runs_nothing(tmp_path: Path, env: Any) -> None:
    marker = tmp_path / "ran"
    extra = hostile.model_with_extra_entry(SHIPPED, tmp_path / "extra.zip", marker)
    with pytest.raises(ValueError, match=r"data entry 'evil' is a pickled object.*refused"):
        load_policy(extra, env)
    hidden = hostile.model_with_hidden_payload(SHIPPED, tmp_path / "hidden.zip", marker)
    policy = load_policy(hidden, env)  # the genuine entries are rebuilt, the payload never read
    obs, _ = env.reset(seed=0, options={"scene": "paper-1"})
    assert policy(obs).shape == (6,)
    assert not marker.exists()


@pytest.mark.slow
def test_eval_and_demo_run_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    extra = hostile.model_with_extra_entry(SHIPPED, tmp_path / "extra.zip", marker)
    hidden = hostile.model_with_hidden_payload(SHIPPED, tmp_path / "hidden.zip", marker)
    base = ["--scenes", "paper-1", "--seeds", "1", "--steps", "5", "--no-illusion"]
    assert cli.main(["eval", "--out", str(tmp_path / "e1"), *base, "--policy", str(extra)], handle_errors=True) == 2
    assert not (tmp_path / "e1" / "runs").exists() or not any((tmp_path / "e1" / "runs").iterdir())
    assert cli.main(["eval", "--out", str(tmp_path / "e2"), *base, "--policy", str(hidden)], handle_errors=True) == 0
    assert (tmp_path / "e2" / "results.json").is_file()
    assert (
        cli.main(["demo", "--out", str(tmp_path / "d1"), "--steps", "5", "--policy", str(extra)], handle_errors=True)
        == 2
    )
    assert (
        cli.main(["demo", "--out", str(tmp_path / "d2"), "--steps", "5", "--policy", str(hidden)], handle_errors=True)
        == 0
    )
    assert not marker.exists()


@pytest.mark.parametrize("name", sorted(SHIPPED_NAMES))
def test_shipped_model_acts_as_sb3_load_did(env: Any, name: str) -> None:
    """Same spaces as the pickled ones and the same action distribution on 60 observations."""
    from stable_baselines3 import PPO

    path = Path(shipped_model(name))
    new = load_policy(path, env)
    old = PPO.load(path, device="cpu")  # the shipped files are ours: the reference loader
    assert new.model.observation_space == old.observation_space
    assert new.model.action_space == old.action_space
    naive = make_policy("naive", env, 3)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=3, options={"scene": "paper-4"})
    same = 0
    for i in range(60):
        seen = new.driver.observe(obs)  # with the policy's pushes (``pushed``) when it observes them
        po = new.observation.observation(seen) if i % 2 == 0 else new.model.observation_space.sample()
        a_new, _ = new.model.predict(po, deterministic=True)
        a_old, _ = old.predict(po, deterministic=True)
        with torch.no_grad():
            t = new.model.policy.obs_to_tensor(po)[0]
            logits_new: Any = new.model.policy.get_distribution(t).distribution
            logits_old: Any = old.policy.get_distribution(t).distribution
            assert torch.equal(logits_new.logits, logits_old.logits)
        same += int(np.array_equal(a_new, a_old))
        obs, *_ = env.step(naive(obs) if rng.random() < 0.9 else env.action_space.sample())
    assert same == 60


def _rewrite(tmp_path: Path, edit: Any, name: str = "m.zip") -> Path:
    with zipfile.ZipFile(SHIPPED) as archive:
        members = {n: archive.read(n) for n in archive.namelist()}
    edit(members)
    target = tmp_path / name
    with zipfile.ZipFile(target, "w") as archive:
        for n, raw in members.items():
            archive.writestr(n, raw)
    return target


def test_refusals_name_the_problem(tmp_path: Path, env: Any) -> None:
    def data_edit(change: Any) -> Any:
        def edit(members: dict[str, bytes]) -> None:
            data = json.loads(members["data"])
            change(data)
            members["data"] = json.dumps(data).encode()

        return edit

    evil_class = {":type:": "x", ":serialized:": base64.b64encode(pickle.dumps(hostile._Payload("1"))).decode()}
    cases = {
        "policy_class": (data_edit(lambda d: d.update(policy_class=evil_class)), "more than name a class"),
        "off-list class": (
            data_edit(lambda d: d.update(policy_class={":serialized:": base64.b64encode(pickle.dumps(Path)).decode()})),
            "not one this project trains",
        ),
        "kwargs": (data_edit(lambda d: d.update(policy_kwargs=evil_class)), "'policy_kwargs' is a pickled"),
        "pth": (lambda m: m.update({"policy.pth": pickle.dumps(hostile._Payload("1"))}), "not a file of tensors"),
        "no data": (lambda m: m.pop("data"), "not a Stable-Baselines3 model zip"),
        "data list": (lambda m: m.update(data=b"[]"), "must be a JSON object"),
        "weights": (
            lambda m: m.update({"policy.pth": _torch_bytes({"x": torch.zeros(2)})}),
            "weights do not fit",
        ),
    }
    for name, (edit, message) in cases.items():
        path = _rewrite(tmp_path, edit, f"{name.replace(' ', '_')}.zip")
        with pytest.raises(ValueError, match=message):
            load_policy(path, env)
    (tmp_path / "garbage.zip").write_bytes(b"PK\x03\x04" + bytes(100))
    with pytest.raises(ValueError, match="not a Stable-Baselines3 model zip"):
        load_policy(tmp_path / "garbage.zip", env)


def _torch_bytes(value: Any) -> bytes:
    import io

    buffer = io.BytesIO()
    torch.save(value, buffer)
    return buffer.getvalue()


def test_class_reference_reads_opcodes_only() -> None:
    ref = class_reference({":serialized:": base64.b64encode(pickle.dumps(Path)).decode()}, "x")
    assert ref == ("pathlib", "Path")
    file = read_model_file(SHIPPED)
    assert file.policy == ("stable_baselines3.common.policies", "MultiInputActorCriticPolicy")
    assert file.algo == "ppo" and "observation_space" not in file.data


def test_every_malformed_model_is_one_line_naming_the_file_and_the_field(
    tmp_path: Path, env: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The cases of ``hostile_inputs.broken_models``: a zip bomb (six members of zeros; the cap is lowered
    so that 6 x 1 MB passes it, not 6 x 250 MB), huge or negative layer widths, a ``data`` nested 200,000
    deep, an encrypted or method-99 member, bad step counts, payloads and NaN inside ``selfdisc.reach``."""
    from selfdisc_gym.agents.policies import model_file

    monkeypatch.setattr(model_file, "MAX_MODEL_BYTES", 4 << 20)
    marker = tmp_path / "ran"
    fields = {
        "net-arch-40000": "at most 4000000",
        "net-arch-3000": "at most 4000000",
        "net-arch-negative": "policy_kwargs.net_arch: layer widths must be >= 1",
        "net-arch-text": "policy_kwargs.net_arch must be a list of layer widths",
        "timesteps-inf": "'num_timesteps' must be a finite number",
        "timesteps-list": "num_timesteps must be an integer",
        "timesteps-negative": "num_timesteps must be an integer",
        "payload-in-reach": "'selfdisc.reach' is a pickled object",
        "payload-deeper": "'selfdisc.reach.rest[0]' is a pickled object",
        "travel-speed-nan": "'selfdisc.reach.travel_speed' must be a finite number",
        "travel-speed-text": "ReachConfig.travel_speed must be a finite number",
        "rest-short": "ReachConfig.rest must be 3 finite numbers",
        "repeat-zero": "action_repeat must be an integer >= 1",
        "keys-text": "selfdisc.observation_keys must be a list",
        "meta-list": "'selfdisc' must be a JSON object",
        "data-deep": "data: not valid JSON here: nested 200001 levels deep",
        "data-not-utf8": "data: not UTF-8",
        "pth-legacy": "policy.pth is not a file of tensors saved by torch",
        "encrypted": "data is encrypted",
        "method-99": "data uses compression method 99",
        "bomb": "declare 7",
        "garbage": "not a Stable-Baselines3 model zip",
    }
    cases = hostile.broken_models(SHIPPED, tmp_path, marker, bomb_bytes=1 << 20)
    assert set(cases) == set(fields)
    for name, (path, what) in cases.items():
        with pytest.raises(ValueError) as error:
            load_policy(path, env)
        message = str(error.value)
        assert fields[name] in message and str(path) in message and "\n" not in message, (what, message)
    assert not marker.exists()


def test_parameter_count_is_the_networks_before_it_is_built(env: Any) -> None:
    from selfdisc_gym.agents.policies.model_file import parameter_count, policy_kwargs

    policy = load_policy(SHIPPED, env)
    built = sum(p.numel() for p in policy.model.policy.parameters())
    counted = parameter_count(
        policy_kwargs(read_model_file(SHIPPED)), policy.model.observation_space, policy.model.action_space
    )
    assert built <= counted <= 1.05 * built
