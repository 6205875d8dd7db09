"""The release and the core install: the sdist and wheel an index would get, and the wheel without extras.

Builds the release once (``python -m build --no-isolation``, with the suite's own setuptools: the sdist,
then the wheel from the unpacked sdist, as an index's users build it), has ``twine check --strict`` read
both as an index would, and installs the wheel into a fresh virtual environment (pip resolves the five
core dependencies, from its cache when it has them: about 25 s). In that environment it steps
``SelfPerception(gym.make(...))``, checks that torch, Stable-Baselines3 and matplotlib are absent, and that
the commands needing an extra say which one. The wheel's metadata must list exactly the core
dependencies and the extras of pyproject.toml and classifiers true to ``Requires-Python``; the README's
links must name files of the checkout.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import tarfile
import venv
import zipfile
from collections.abc import Iterator
from email.parser import Parser
from pathlib import Path

import pytest

import selfdisc_gym

ROOT = Path(__file__).resolve().parents[1]

CORE = {"gymnasium", "pybullet", "numpy", "opencv-python-headless", "numba"}
EXTRAS = {"train", "video", "ray", "zoo", "all", "test"}

PROBE = """
import importlib.util, json, sys
import gymnasium as gym
import numpy as np
import selfdisc_gym
from selfdisc_gym.wrappers import SelfPerception
env = SelfPerception(gym.make("SelfDiscover-v0"))
obs, info = env.reset(seed=0)
for _ in range(3):
    obs, reward, terminated, truncated, info = env.step(np.zeros(6, np.float32))
env.close()
absent = [m for m in ("torch", "stable_baselines3", "matplotlib", "imageio", "ray") if importlib.util.find_spec(m) is None]
print(json.dumps({"self_map": list(obs["self_map"].shape), "heavy": sorted(m for m in sys.modules if m.split(".")[0] in ("torch", "stable_baselines3")), "absent": absent}))
"""


def _run(args: list[str], **kwargs: object) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, capture_output=True, text=True, timeout=600, **kwargs)  # type: ignore[call-overload]


@pytest.fixture(scope="module")
def dist(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder of the release: ``python -m build``'s sdist and the wheel built from it."""
    pytest.importorskip("build", reason="the [test] extra")
    out = tmp_path_factory.mktemp("dist")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}  # its "skipping" warnings
    done = _run([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(out), str(ROOT)], env=env)
    shutil.rmtree(ROOT / "selfdisc_gym.egg-info", ignore_errors=True)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "warning" not in (done.stdout + done.stderr).lower(), done.stdout + done.stderr
    return out


@pytest.fixture(scope="module")
def wheel(dist: Path) -> Path:
    (path,) = dist.glob("selfdisc_gym-*.whl")
    return path


def test_twine_accepts_the_sdist_and_the_wheel(dist: Path) -> None:
    pytest.importorskip("twine", reason="the [test] extra")
    files = sorted(str(p) for p in dist.iterdir())
    assert sorted(Path(f).suffix for f in files) == [".gz", ".whl"]
    done = _run([sys.executable, "-m", "twine", "check", "--strict", *files])
    assert done.returncode == 0 and done.stdout.count("PASSED") == 2, done.stdout + done.stderr


@pytest.fixture(scope="module")
def core_env(wheel: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    root = tmp_path_factory.mktemp("core-venv")
    venv.create(root, with_pip=True)
    python = root / "bin" / "python"
    done = _run([str(python), "-m", "pip", "install", "--quiet", "--disable-pip-version-check", str(wheel)])
    assert done.returncode == 0, done.stderr[-3000:]
    yield python


def test_wheel_metadata_has_the_core_and_the_extras(wheel: Path) -> None:
    with zipfile.ZipFile(wheel) as z:
        name = next(n for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        meta = Parser().parsestr(z.read(name).decode())
        names = z.namelist()
    requires = meta.get_all("Requires-Dist") or []
    core = {
        r.split(";")[0].split("[")[0].split(">")[0].split("<")[0].split("=")[0].strip()
        for r in requires
        if "extra ==" not in r
    }
    assert core == CORE
    assert set(meta.get_all("Provides-Extra") or []) == EXTRAS
    torch_extras = {r.split("extra ==")[1].strip(" '\"") for r in requires if r.startswith("torch")}
    assert torch_extras == {"train"}  # torch comes only with [train] (and what includes it)
    for model in ("ppo_reach_seed1", "slot_clone_seed0"):  # each shipped model with its card
        assert {f"selfdisc_gym/agents/models/{model}.zip", f"selfdisc_gym/agents/models/{model}.md"} <= set(names)
    assert "selfdisc_gym/assets/humanoid_left_arm.urdf" in names
    assert "selfdisc_gym/agents/hyperparams/ppo.yml" in names  # rl-zoo3's, read from the install
    # a classifier for each Python release Requires-Python admits, and for no other
    from packaging.specifiers import SpecifierSet

    admitted = SpecifierSet(meta["Requires-Python"])
    listed = {c.rsplit(" ", 1)[1] for c in meta.get_all("Classifier") or [] if re.fullmatch(r".* :: 3\.\d+", c)}
    assert listed == {f"3.{minor}" for minor in range(6, 20) if f"3.{minor}" in admitted}, listed
    # the package says the version its metadata says (pyproject.toml's, the CHANGELOG's latest)
    assert meta["Version"] == selfdisc_gym.__version__, (meta["Version"], selfdisc_gym.__version__)


def test_core_install_runs_env_and_wrapper_without_torch(core_env: Path) -> None:
    done = _run([str(core_env), "-c", PROBE], cwd=core_env.parent)
    assert done.returncode == 0, done.stderr[-3000:]
    out = json.loads(done.stdout.strip().splitlines()[-1])
    assert out["self_map"] == [1, 24, 32] and out["heavy"] == []
    assert out["absent"] == ["torch", "stable_baselines3", "matplotlib", "imageio", "ray"]


def test_core_install_names_the_extra_a_command_needs(core_env: Path, tmp_path: Path) -> None:
    selfdisc = str(core_env.parent / "selfdisc")
    assert _run([selfdisc, "--help"]).returncode == 0
    for args, extra in (
        (["demo", "--out", str(tmp_path), "--steps", "2"], "[video]"),
        (["eval", "--out", str(tmp_path), "--steps", "2"], "[train]"),
        (["train", "--out", str(tmp_path), "--timesteps", "1"], "[train]"),
    ):
        done = _run([selfdisc, *args], cwd=tmp_path)
        assert done.returncode == 2, (args, done.stderr[-2000:])
        assert f"pip install 'selfdisc-gym{extra}'" in done.stderr and "Traceback" not in done.stderr, done.stderr


#: what the sdist must hold besides the packages (MANIFEST.in), whether or not git is at hand
SDIST_MUST_HOLD = (
    "agents/hyperparams/ppo.yml",
    "agents/models/ppo_reach_seed1.md",
    "examples/reuse_pendulum.py",
    "benchmarks/env_speed.py",
    "docs/ARCHITECTURE.md",
    "docs/figures/fig4_discovery.png",
    "tests/conftest.py",
    "tests/env/data/named_scenes.json",
    "agents/models/ppo_reach_seed1.zip",
    "agents/models/slot_clone_seed0.zip",
    "selfdisc_gym/assets/humanoid_left_arm.urdf",
    "Makefile",
    "CHANGELOG.md",
    "LICENSE",
)


def test_sdist_holds_every_tracked_file(dist: Path) -> None:
    (archive,) = dist.glob("selfdisc_gym-*.tar.gz")
    with tarfile.open(archive) as tar:
        held = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    assert set(SDIST_MUST_HOLD) <= held, sorted(set(SDIST_MUST_HOLD) - held)
    if shutil.which("git") and (ROOT / ".git").exists():
        listed = _run(["git", "ls-files"], cwd=ROOT)
        tracked = set(listed.stdout.split()) - {".gitignore"}
        assert listed.returncode == 0 and tracked <= held, sorted(tracked - held)


def test_readme_links_name_files_of_the_checkout() -> None:
    """Every link of the README that is not a web address names a file or folder of this checkout (the
    sdist holds them all). The project has no public address yet, so the links are relative: absolute
    links, and ``[project.urls]``, wait for one."""
    text = (ROOT / "README.md").read_text()
    targets = re.findall(r"\]\(([^)\s]+)\)", text)
    local = [t.split("#", 1)[0] for t in targets if not t.startswith(("https://", "http://", "#"))]
    assert local, targets
    for target in local:
        assert (ROOT / target).exists(), target
