"""Which scenes ``selfdisc eval`` runs, with which seeds, reported under which suite; every error before a run.

Scenes come from two options:

- ``--scenes``: comma-separated scene names (``paper-3``, ``illusion``, ``proc-val-7``), ranges of them
  (``paper-1..paper-10``, ``proc-val-0..proc-val-19``) and scene files (an item ending in ``.json``, read
  by ``selfdisc_gym.scene_files.load_scene_file``: a list of specs, or scene names to spec lists);
- ``--suite``: comma-separated suites, each ``paper`` (the paper scenes) or a procedural split
  (``proc-train``, ``proc-val``, ``proc-test``, ``proc-clutter-train``, ``proc-clutter-val``,
  ``proc-clutter-test``: ``selfdisc_gym.scenes.suite_names``), optionally with a range of its indices
  (``proc-val:20..39``); ``--limit N`` keeps the first N scenes of each.

Without ``--scenes`` the paper scenes are run, unless ``--suite`` is given. A scene's suite, the section
of results.json it is reported under (`suite_of`): ``paper`` for ``paper-N``, the split for a procedural
scene, the file's stem for a scene from a file, ``illusion`` and ``random`` for themselves. Seeds:
``--seeds`` for every scene when given; otherwise 3 (seeds 0, 1, 2) for each scene, 1 (seed 0) for a
procedural scene (`DEFAULT_SEEDS`). Steps per run: ``--steps`` for every scene when given; otherwise
the scene's split's own (``procedural.EPISODE_STEPS``: 1,800 for the ``proc-clutter-*`` scenes) or
`DEFAULT_STEPS` (900, the registered time limit).

Every name is checked and every file read and validated before the first run: an error is a ValueError
naming the option, and for a file the file, the scene and the object (``scene_files.py``).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from selfdisc_gym.agents import checks

from selfdisc_gym.procedural import episode_steps, parse_name
from selfdisc_gym.scene_files import load_scene_file
from selfdisc_gym.scenes import PAPER_SCENE_NAMES, SUITES, is_scene_name, suite_names, unknown_scene_message

#: The paper scenes as a range: "paper-1..paper-10".
DEFAULT_SCENES = f"{PAPER_SCENE_NAMES[0]}..{PAPER_SCENE_NAMES[-1]}"
#: The suite of the paper scenes.
PAPER = "paper"
#: Seeds per scene when ``--seeds`` is not given: a procedural scene's layout is its own draw, one seed each.
DEFAULT_SEEDS = {"scene": 3, "procedural": 1}
#: Steps per run when ``--steps`` is not given and the scene's split has no length of its own: 30 s at 30 Hz.
DEFAULT_STEPS = 900
_RANGE = re.compile(r"(.*?)(\d+)\.\.(.*?)(\d+)")
_SAFE = re.compile(r"[^A-Za-z0-9_.+-]")


@dataclass(frozen=True)
class PlannedScene:
    """One scene of the plan: ``name`` (its key in the run files), what ``env.reset`` takes (``target``: the
    name, or the specs of a file's scene), its ``suite``, its ``seeds``, the ``file`` it came from and the
    ``steps`` of each of its runs."""

    name: str
    target: str | list[dict[str, Any]]
    suite: str
    seeds: tuple[int, ...]
    file: str | None = None
    steps: int = DEFAULT_STEPS

    @property
    def specs(self) -> list[dict[str, Any]] | None:
        """The specs a run record keeps (a file's scene), None for a named scene (its name reproduces it)."""
        return None if isinstance(self.target, str) else self.target


def parse_seeds(text: str, option: str = "--seeds") -> list[int]:
    """ "3" -> seeds 0, 1, 2; "4,7" (or "7,") -> exactly those seeds."""
    try:
        count = int(text) if "," not in text else None
        if count is not None and count < 1:
            raise ValueError
        seeds = [int(s) for s in text.split(",") if s.strip()] if count is None else []
    except ValueError:
        raise ValueError(
            f"{option}: expected a count N >= 1 or a comma-separated list of seeds >= 0, got {text!r}"
        ) from None
    if count is not None:  # bounded (agents/checks.py): a huge count is refused, not a MemoryError
        return list(range(checks.seed_count(count, option)))
    if not seeds or min(seeds) < 0:
        raise ValueError(f"{option}: expected seeds >= 0, got {text!r}")
    return checks.seed_values(list(dict.fromkeys(seeds)), option)


def expand_range(item: str, option: str) -> list[str]:
    """ "paper-1..paper-3" -> ["paper-1", "paper-2", "paper-3"]; an item without ".." -> [item]."""
    if ".." not in item:
        return [item]
    m = _RANGE.fullmatch(item)
    if m is None or m.group(1) != m.group(3) or int(m.group(2)) > int(m.group(4)):
        raise ValueError(f"{option}: expected a range like 'paper-1..paper-10', got {item!r}")
    return [f"{m.group(1)}{i}" for i in range(int(m.group(2)), int(m.group(4)) + 1)]


def suite_of(name: str) -> str:
    """The suite a named scene is reported under: ``paper``, the procedural split, or the name itself."""
    if name in PAPER_SCENE_NAMES:
        return PAPER
    parsed = parse_name(name)
    return parsed[0] if parsed is not None else name


def run_name(name: str) -> str:
    """A scene's name as it may stand in a run file's name (characters outside ``[A-Za-z0-9_.+-]`` -> ``_``)."""
    return _SAFE.sub("_", name)


def _named(name: str, option: str) -> str:
    if not is_scene_name(name):
        raise ValueError(f"{option}: {unknown_scene_message(name)}")
    return name


def _suite(item: str, limit: int | None) -> list[str]:
    split, _, span = item.partition(":")
    split = split.strip()
    if split == PAPER:
        names = list(PAPER_SCENE_NAMES)
    elif split in SUITES:
        names = suite_names(split)
    else:
        raise ValueError(
            f"--suite: expected {PAPER!r} or one of {', '.join(SUITES)} (e.g. 'proc-val:0..19'), got {item!r}"
        )
    if span:
        m = re.fullmatch(r"\s*(\d+)\.\.(\d+)\s*", span)
        if m is None or int(m.group(1)) > int(m.group(2)) or int(m.group(2)) >= len(names):
            raise ValueError(
                f"--suite: expected a range of indices 'FIRST..LAST' within 0..{len(names) - 1} after "
                f"'{split}:', got {span!r}"
            )
        names = names[int(m.group(1)) : int(m.group(2)) + 1]
    return names[:limit] if limit is not None else names


def scene_steps(target: str | list[dict[str, Any]], steps: int | None = None) -> int:
    """The steps of a run on ``target`` (a scene name or a file's specs): ``steps`` (``--steps``) when
    given, else its split's own length (``procedural.episode_steps``), else `DEFAULT_STEPS`."""
    if steps is not None:
        return steps
    own = episode_steps(target) if isinstance(target, str) else None
    return DEFAULT_STEPS if own is None else own


def plan_scenes(
    scenes: str | None,
    suite: str | None = None,
    limit: int | None = None,
    seeds: str | None = None,
    steps: int | None = None,
) -> list[PlannedScene]:
    """The scenes of ``--scenes`` (None: the paper scenes unless ``suite`` is given), then those of
    ``--suite``, each once, with its seeds and steps (`scene_steps`: ``steps`` when given); every name
    checked and every file validated here."""
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int) or limit < 1):
        raise ValueError(f"--limit: expected a number of scenes >= 1 per suite, got {limit!r}")
    if limit is not None and not suite:
        raise ValueError("--limit: applies to the scenes of --suite; give --suite (e.g. --suite proc-val --limit 20)")
    fixed = None if seeds is None else tuple(parse_seeds(seeds))
    if scenes is None and not suite:
        scenes = DEFAULT_SCENES
    out: dict[str, PlannedScene] = {}

    def add(name: str, target: str | list[dict[str, Any]], group: str, file: str | None = None) -> None:
        key = run_name(name)
        if key in out:
            if out[key].target != target:
                raise ValueError(
                    f"--scenes: two different scenes are named {name!r} "
                    f"({out[key].file or 'a built-in scene'} and {file or 'a built-in scene'}); rename one"
                )
            return
        procedural = isinstance(target, str) and parse_name(target) is not None
        n = DEFAULT_SEEDS["procedural" if procedural else "scene"]
        chosen = fixed if fixed is not None else tuple(range(n))
        out[key] = PlannedScene(key, target, group, chosen, file, scene_steps(target, steps))

    for item in (s.strip() for s in (scenes or "").split(",")):
        if not item:
            continue
        if item.lower().endswith(".json"):
            stem = Path(item).stem
            for name, specs in load_scene_file(item).items():
                if is_scene_name(name):  # a file may name a built-in scene: it stands for itself
                    add(name, name, run_name(stem), item)
                else:
                    add(name, specs, run_name(stem), item)
            continue
        for name in expand_range(item, "--scenes"):
            add(_named(name, "--scenes"), name, suite_of(name))
    for item in (s.strip() for s in (suite or "").split(",")):
        if item:
            for name in _suite(item, limit):
                add(name, name, suite_of(name))
    if not out:
        raise ValueError(f"--scenes: expected at least one scene name or scene file, got {scenes!r}")
    return list(out.values())
