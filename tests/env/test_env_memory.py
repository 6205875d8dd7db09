"""Memory of repeated resets: no Python objects left behind, RSS flat, mesh visuals unchanged."""

from __future__ import annotations

import collections
import gc
import importlib.util
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from selfdisc_gym import meshes
from selfdisc_gym.env import SelfDiscoverEnv

_HAS_PROC = os.path.exists("/proc/self/statm")
_BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "reset_memory.py"


def _benchmark() -> object:
    spec = importlib.util.spec_from_file_location("reset_memory", _BENCH)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _list_count() -> int:
    gc.collect()
    return collections.Counter(type(o).__name__ for o in gc.get_objects())["list"]


@pytest.mark.parametrize("scene", ["paper-9", "illusion", "random"])
def test_resets_leave_no_python_lists_behind(scene: str) -> None:
    """pybullet keeps references to the mesh lists it is given; the env hands it the same lists each time.

    Before the fix every reset of paper-9 left 24 lists behind (the cylinder's vertices), illusion's
    truck and sticker more, random scenes a varying number.
    """
    env = SelfDiscoverEnv(scene=scene)
    try:
        for i in range(20):
            env.reset(seed=i)
        before = _list_count()
        for i in range(60):
            env.reset(seed=100 + i)
        grown = _list_count() - before
    finally:
        env.close()
    assert grown == 0, f"{grown} lists left behind by 60 resets of {scene}"


def test_uploader_holds_one_buffer_per_vertex_count_and_index_set() -> None:
    env = SelfDiscoverEnv(scene="random")
    try:
        for i in range(40):
            env.reset(seed=i)
        # random scenes hold cylinders (10 sides), spheres, truck wheels (8 sides) and flat stickers of
        # a few polygon sizes: a handful of distinct buffers however many resets
        held = env._mesh_uploader.n_buffers
        for i in range(40, 80):
            env.reset(seed=i)
        assert env._mesh_uploader.n_buffers <= 2 * 8
        assert env._mesh_uploader.n_buffers - held <= 4
    finally:
        env.close()


def test_uploaded_mesh_renders_exactly_as_the_mesh_passed_directly() -> None:
    env = SelfDiscoverEnv()
    try:
        env.reset(seed=0)
        c = env.world.client
        view = c.computeViewMatrix([0.3, 0.2, 0.3], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0])
        proj = c.computeProjectionMatrixFOV(40.0, 4 / 3, 0.02, 3.0)
        uploader = meshes.MeshUploader()
        rng = np.random.default_rng(3)

        def image(make_visual: object) -> np.ndarray:
            c.resetSimulation()
            c.createMultiBody(0, -1, make_visual(), [0.0, 0.0, 0.0])  # type: ignore[operator]
            return np.asarray(c.getCameraImage(96, 72, view, proj, renderer=c.ER_TINY_RENDERER)[2])

        for _ in range(6):
            r, h = float(rng.uniform(0.02, 0.05)), float(rng.uniform(0.04, 0.12))
            for mesh in (meshes.cylinder(r, h), meshes.sphere(r)):
                direct = image(lambda m=mesh: c.createVisualShape(c.GEOM_MESH, vertices=m[0], indices=m[1]))
                reused = image(lambda m=mesh: uploader.visual(c, m))
                assert (direct != 255).any()  # the object is in view
                assert np.array_equal(direct, reused)
    finally:
        env.close()


def _rss_growth(resets: int) -> float:
    before, after = _benchmark().measure("paper-9", resets)  # type: ignore[attr-defined]
    return after - before


@pytest.mark.skipif(not _HAS_PROC or sys.platform != "linux", reason="reads /proc/self/statm")
def test_300_resets_of_paper_9_grow_rss_by_under_0_75_mb() -> None:
    """At most 2.5 kB a reset (5 MB over 2000 resets) after a warm-up; before the fix 300 resets grew about 2.8 MB."""
    grown = _rss_growth(300)
    assert grown < 5.0 * 300 / 2000, f"{grown:.2f} MB"
