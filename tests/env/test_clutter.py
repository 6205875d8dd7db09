"""The cluttered suites (proc-clutter-*): names, seeds, their distributions and layout checks, and the
other suites unchanged by their coming."""

from __future__ import annotations

import hashlib
import json
import math
from collections import Counter
from collections.abc import Iterator

import numpy as np
import pytest
from selfdisc_gym.wrappers.attention_config import AttentionConfig

from selfdisc_gym import procedural, scene_checks
from selfdisc_gym.env import SelfDiscoverEnv
from selfdisc_gym.objects import TABLE_RGBA
from selfdisc_gym.scenes import SUITES, is_scene_name, scene_specs, suite_names, validate_scene

CLUTTER_VAL = suite_names("proc-clutter-val")
#: the first 30 validation scenes, generated once for the module
SAMPLE = {name: scene_specs(name) for name in CLUTTER_VAL[:30]}


@pytest.fixture(scope="module")
def quiet() -> Iterator[SelfDiscoverEnv]:
    e = SelfDiscoverEnv(image_noise=0.0, light_variation=0.0)
    yield e
    e.close()


def _digest(names: list[str]) -> str:
    return hashlib.sha256(json.dumps([scene_specs(n) for n in names], sort_keys=True).encode()).hexdigest()


def test_the_other_suites_are_unchanged_by_the_clutter_suites() -> None:
    """Digests of the specs before the clutter suites existed (main at e13f6f9; proc-test at its seed offset
    of 14,000,000, computed with that generator)."""
    assert (
        _digest(suite_names("proc-train")[:100]) == "0fc9cd00ed4ecc4ad058c00afe71de147b6f46ce9553a45c73f83a750eb807ed"
    )
    assert _digest(suite_names("proc-val")) == "11857afb49e6279f8ac96b6f07d14d2dfbe57933a0710ed0dc63f6621def4f1e"
    assert _digest(suite_names("proc-test")) == "6cf74b2d6399316dc1e264fd851bdf17bc711f6baefaa37ff5c557b4559127d1"


def test_clutter_layouts_are_pinned() -> None:
    """A change of the clutter generator changes its suites: this digest must then be updated on purpose."""
    assert _digest(CLUTTER_VAL[:5])[:16] == CLUTTER_DIGEST


CLUTTER_DIGEST = "a9b490210878a661"


def test_clutter_names_sizes_seeds_and_steps() -> None:
    sizes = {s: len(suite_names(s)) for s in procedural.CLUTTER}
    assert sizes == {"proc-clutter-train": 1000, "proc-clutter-val": 100, "proc-clutter-test": 100}
    assert set(procedural.CLUTTER) <= set(SUITES)
    assert is_scene_name("proc-clutter-test-99") and not is_scene_name("proc-clutter-test-100")
    assert not is_scene_name("proc-clutter-7") and not is_scene_name("proc-clutter-val-07")
    seeds = {s: {procedural.scene_seed(n) for n in suite_names(s)} for s in procedural.SPLITS}
    assert len(set().union(*seeds.values())) == sum(len(v) for v in seeds.values())  # disjoint
    # far beyond every proc-test offset used so far (2,000,000 .. 14,000,000, one more per redraw)
    assert min(min(seeds[s]) for s in procedural.CLUTTER) >= 100_000_000
    assert procedural.episode_steps("proc-clutter-val-3") == 1800 and procedural.episode_steps("proc-val-3") is None
    assert scene_specs("proc-clutter-val-4") == procedural.generate_clutter(procedural.scene_seed("proc-clutter-val-4"))


def test_clutter_scenes_hold_more_objects_than_slots_a_third_distractors_and_a_chain() -> None:
    slots = AttentionConfig().n_slots
    counts: Counter[str] = Counter()
    sizes: Counter[int] = Counter()
    for name, specs in SAMPLE.items():
        n = len(specs)
        distractors = sum(s["kind"] != "movable" for s in specs)
        chains = {scene_checks.chain_of(s["name"]) for s in specs} - {None}
        assert 7 <= n <= 10 and n > slots, (name, n)
        assert math.ceil(n / 3) <= distractors <= n // 2, (name, n, distractors)
        assert chains and chains <= {1, 2}, (name, chains)
        assert len({s["name"] for s in specs}) == n, name
        sizes[n] += 1
        for s in specs:
            what = "print" if s["name"].startswith("table-tone") else s["name"].split(" (")[0].split(" ")[-1]
            counts[f"{s['kind']} {what}"] += 1
            if what == "print":
                shift = np.abs(np.array(s["rgba"][:3]) - TABLE_RGBA[:3])
                assert s["kind"] == "sticker" and np.all((shift >= 0.06 - 1e-4) & (shift <= 0.12 + 1e-4)), s
    assert set(sizes) == {7, 8, 9, 10}, sizes
    for key in ("fixed post", "fixed block", "sticker sticker", "sticker print", "movable box", "movable ball"):
        assert counts[key] >= 3, (key, counts)


def test_clutter_layouts_pass_the_checks_apart_visible_reachable() -> None:
    for name in CLUTTER_VAL[:6]:
        assert scene_checks.layout_problems(SAMPLE[name]) == [], name
    for specs in SAMPLE.values():  # chains touch, the rest keep the gap
        bodies = [scene_checks.Body(s) for s in validate_scene(specs)]
        assert scene_checks.problems_of(bodies) == []


def test_clutter_objects_are_seen_by_the_env_camera(quiet: SelfDiscoverEnv) -> None:
    """Every object of three clutter scenes shows >= 60 % of the pixels it has alone in the scene."""
    for name in CLUTTER_VAL[:3]:
        specs = SAMPLE[name]
        _, info = quiet.reset(seed=0, options={"scene": name})
        shown = np.bincount(info["seg"].ravel(), minlength=2 + len(specs))
        for k, spec in enumerate(specs):
            _, alone = quiet.reset(seed=0, options={"scene": [spec]})
            full = int((alone["seg"] == 2).sum())
            assert full >= 20, (name, spec["name"], full)
            assert shown[2 + k] >= 0.6 * full, (name, spec["name"], int(shown[2 + k]), full)
