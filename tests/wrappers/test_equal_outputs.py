"""The compiled stack gives the outputs of 0.14's numpy / OpenCV stack, bit for bit.

tests/wrappers/data/equal_outputs.json holds the digests of one naive-motion episode (paper-8, seed 0, 46
frames, depth on) as 0.14's stack perceived it, written by
``python benchmarks/perception_speed.py --record-digests tests/wrappers/data/equal_outputs.json --steps 45
--against <0.14 checkout>``. The episode is replayed here and every percept (maps, masks, beliefs, ids,
saliency, V_M) must have the recorded digest. The observations' digests are recorded too, so a failure says
whether the env's frames or the perception's outputs moved.
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path
from types import ModuleType

from selfdisc_gym.wrappers import PerceptionConfig, PerceptionStack

ROOT = Path(__file__).resolve().parents[2]
RECORD = json.loads((Path(__file__).parent / "data" / "equal_outputs.json").read_text())


def bench() -> ModuleType:
    spec = importlib.util.spec_from_file_location("perception_speed", ROOT / "benchmarks" / "perception_speed.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_recorded_episode_is_perceived_as_0_14_perceived_it() -> None:
    b = bench()
    w, h = RECORD["size"]
    frames, _ = b.record_frames(w, h, RECORD["steps"], RECORD["seed"], RECORD["scene"])
    assert [b.digest(o) for o in frames] == RECORD["observations"], "the env's frames differ from the record's"
    stack = PerceptionStack((h, w), frames[0]["accel"].size, PerceptionConfig())
    got = [b.digest(b.step_stack(stack, o)) for o in frames]
    differ = [i for i, (x, y) in enumerate(zip(got, RECORD["percepts"], strict=True)) if x != y]
    assert not differ, f"percepts differ from {RECORD['stack']}'s from frame {differ[0]} on ({len(differ)} frames)"


def test_a_changed_default_changes_the_digests() -> None:
    """The check can fail: three more hue bins perceive the same frames otherwise."""
    b = bench()
    w, h = RECORD["size"]
    frames, _ = b.record_frames(w, h, 5, RECORD["seed"], RECORD["scene"])
    config = PerceptionConfig()
    from dataclasses import replace

    other = replace(config, attention=replace(config.attention, hue_bins=config.attention.hue_bins + 3))
    stack = PerceptionStack((h, w), frames[0]["accel"].size, other)
    got = [b.digest(b.step_stack(stack, o)) for o in frames]
    assert got != RECORD["percepts"][: len(got)]
