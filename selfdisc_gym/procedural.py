"""Procedural scene suites: ``proc-train-<i>`` (i in 0..999), ``proc-val-<i>`` (0..99), ``proc-test-<i>`` (0..99),
and the cluttered ``proc-clutter-train-<i>`` (0..999), ``proc-clutter-val-<i>``, ``proc-clutter-test-<i>`` (0..99).

A suite scene is a pure function of its name: the name gives a seed (split offset + i: train 0..999,
val 1,000,000.., test 14,000,000.. (``SPLITS``); disjoint ranges, so no two names share a seed), the seed a generator
``np.random.default_rng([ROOT_ENTROPY, seed])`` of its own, and the generator the specs. The same name
gives the same specs on every machine and every call; the env's ``reset(seed=...)`` varies only the
image noise, the light and the home-pose jitter, never the layout. Nothing may be tuned or trained on
``proc-test``.

Distributions (lengths in m, half-extents for boxes; table frame, see specs.py):

- Objects per scene: 2 to 5, uniform. The scene is filled with *items* until it holds that many
  objects: a movable object (probability 0.5), a fixed one (0.2), a sticker (0.15), or a chain
  (0.15, when two or more places are left; otherwise a movable object).
- Movable: box (0.4; half-extents x, y U[0.02, 0.04], z U[0.02, 0.045], yaw U[-pi/2, pi/2], mass
  U[0.08, 0.25] kg), cylinder (0.25; radius U[0.02, 0.04], height U[0.04, 0.10], mass U[0.08, 0.25]),
  sphere (0.2; radius U[0.025, 0.04], mass U[0.05, 0.12]), truck (0.15; the illusion scene's truck
  scaled by U[0.85, 1.1], yaw U[-pi, pi], mass U[0.15, 0.3]).
- Fixed: block (0.5; box, half-extents x, y U[0.025, 0.05], z U[0.025, 0.06], yaw U[-pi/2, pi/2]) or
  post (0.5; cylinder, radius U[0.02, 0.035], height U[0.08, 0.12]). Nothing is taller than 12 cm.
- Sticker: box sticker (0.6; the printed drawing of a box with half-extents U[0.025, 0.04] each, yaw
  U[-pi/2, pi/2]) or disc sticker (0.4; radius U[0.025, 0.045]).
- Chain: 2 (0.7) or 3 (0.3) movable objects side by side, 1 mm apart (touching: pushing one pushes the
  next), as in ``paper-8``: boxes (0.75; square, half-side U[0.022, 0.032], half-height U[0.02, 0.04])
  or cylinders (0.25; radius U[0.022, 0.032], height U[0.05, 0.09]), in a line turned U[-0.35, 0.35] rad
  from the table's y axis (left-right in the camera's view), each its own colour.
- Colour: with probability 0.3 a look-alike, within +-0.03 per channel of the table's top (``tan``),
  the floor (``charcoal``), the arm's links (``silver``), the hand (``steel blue``) or the torso
  (``slate``) (``specs.TABLE_RGBA``, ``specs.FLOOR_RGBA``, the materials of
  ``assets/humanoid_left_arm.urdf``); otherwise one of twelve named colours, within +-0.03 per channel.
  A sticker is never table-coloured (a print the colour of the table is no drawing).
- Place: each item's centre uniform over ``specs.OBJECT_AREA``, redrawn (at most 30 times, then the
  item is redrawn; after 40 failed items the whole scene) until the layout passes ``scene_checks.layout_problems``:
  footprints at least ``GAP`` apart (chain members: touching, within ``specs.OVERLAP_TOLERANCE``; a
  sticker's footprint is its whole printed drawing); every object *visible*: its outline, top and
  bottom, projects inside the default 160x120 image with a ``IMAGE_MARGIN_PX`` margin through the head
  camera (``scene_geometry.project``), and the rays from the eye to its top's centre and to at least
  ``MIN_VISIBLE_FRACTION`` of eight points on its top are not blocked by a taller object or by the arm
  at home (capsules of radius ``ARM_RADIUS`` around its links, covering the home jitter); every object
  *reachable*: one of its four push starts (the hand's centre ``HAND_CLEARANCE`` beyond its outline
  along the table's +-x or +-y, 2 cm above the table) is reached by ``robot.hand_down_ik`` within 5 mm
  (``robot.hand_tip_fk``) with every joint inside its limits, and the hand there (a disc of radius
  ``HAND_RADIUS``) is clear of the other solid objects. At least one object is movable.
- Names say what an object is: ``"red box"``, ``"grey post (fixed)"``, ``"blue disc sticker"``,
  ``"tan cylinder (chain 1)"``; a repeated name gets a number: ``"red box 2"``, ``"red box 2 (chain 1)"``. Every number is rounded to 4 decimals (0.1 mm).

Clutter (``proc-clutter-*``, `generate_clutter`; seeds 100,000,000.., 101,000,000.., 102,000,000.., disjoint
from the other splits' and from every proc-test offset used so far; episodes of ``EPISODE_STEPS`` = 1,800
steps by default, where the order in which things are pushed matters): the same objects, colours, names
and layout checks as above, in other proportions.

- Objects per scene: 7 to 10, uniform (drawn once per seed, kept when the scene is redrawn): always more than the six working-memory slots
  (``AttentionConfig.n_slots``), so that not everything is attended at once.
- Distractors: a third to a half of them, uniform in ``ceil(n / 3)..floor(n / 2)``, each a fixed post
  (0.35; as above), a fixed block (0.15), a sticker (0.3; as above) or a table-tone print (0.2: a box or
  disc sticker, 0.6 / 0.4, the table's colour made lighter or darker by U[0.06, 0.12] per channel, named
  ``"table-tone box sticker"``: a faint print on the table that segments like a flat thing of its own).
- The rest are movable: one chain (3 members with probability 0.3 when at least 4 movable objects are
  left, else 2), a second chain with probability 0.4 when at least 4 are left after the first, then
  single movable objects (as above).
- Place: chains first, then the other items in a shuffled order, each as above (30 places an item,
  then the item is redrawn; after 40 failed items the whole scene is redrawn).
"""

from __future__ import annotations

import functools
import json
import math
import re
from typing import Any

import numpy as np

from selfdisc_gym.scene_checks import CHAIN_GAP, Body, problems_of
from selfdisc_gym.specs import FLOOR_RGBA, OBJECT_AREA, TABLE_RGBA, validate_scene

#: Split -> (number of scenes, seed offset). The seed ranges are disjoint by construction. proc-test's
#: offset moves (a redrawn split) whenever a change to the perception comes after the split's figures
#: had been looked at, so that they are held out again (CHANGELOG lists each redraw; docs/METHOD.md
#: "Held-out splits").
SPLITS: dict[str, tuple[int, int]] = {
    "proc-train": (1000, 0),
    "proc-val": (100, 1_000_000),
    "proc-test": (100, 14_000_000),
    "proc-clutter-train": (1000, 100_000_000),
    "proc-clutter-val": (100, 101_000_000),
    "proc-clutter-test": (100, 102_000_000),
}
#: The cluttered splits (`generate_clutter`); the others are made by `generate`.
CLUTTER = ("proc-clutter-train", "proc-clutter-val", "proc-clutter-test")
#: Steps of an episode on a split's scenes unless the caller asks for others (``selfdisc eval --steps``);
#: a split not named here has no default of its own (the caller's, 900 in ``selfdisc eval``).
EPISODE_STEPS: dict[str, int] = dict.fromkeys(CLUTTER, 1800)
#: Fixed root of every suite generator (with the scene's seed): changing it changes every suite.
ROOT_ENTROPY = 0x5E1F_D15C
_NAME = re.compile(
    r"(proc-train|proc-val|proc-test|proc-clutter-train|proc-clutter-val|proc-clutter-test)-(0|[1-9][0-9]{0,6})"
)

_PALETTE = {
    "red": (0.85, 0.15, 0.12), "green": (0.15, 0.65, 0.2), "blue": (0.15, 0.3, 0.85), "yellow": (0.95, 0.85, 0.1),
    "orange": (0.95, 0.5, 0.1), "purple": (0.55, 0.2, 0.7), "cyan": (0.1, 0.8, 0.85), "magenta": (0.9, 0.2, 0.6),
    "white": (0.95, 0.95, 0.92), "pink": (1.0, 0.6, 0.7), "teal": (0.0, 0.5, 0.5), "brown": (0.45, 0.3, 0.15),
}  # fmt: skip
#: Colours close to the stage's and the robot's (specs.py; the materials of assets/humanoid_left_arm.urdf).
LOOKALIKES = {
    "tan": TABLE_RGBA[:3], "charcoal": FLOOR_RGBA[:3], "silver": (0.80, 0.80, 0.84),
    "steel blue": (0.30, 0.45, 0.75), "slate": (0.55, 0.57, 0.62),
}  # fmt: skip


def parse_name(name: Any) -> tuple[str, int] | None:
    """(split, index) of a suite scene name such as ``"proc-val-7"``; None if it is not one."""
    m = _NAME.fullmatch(name) if isinstance(name, str) else None
    if m is None or int(m.group(2)) >= SPLITS[m.group(1)][0]:
        return None
    return m.group(1), int(m.group(2))


def suite_names(split: str) -> list[str]:
    """All scene names of a split, in order: ``suite_names("proc-test")`` -> ["proc-test-0", ..., "proc-test-99"]."""
    if not isinstance(split, str) or split not in SPLITS:
        raise ValueError(f"unknown suite {split!r}; the suites are {', '.join(SPLITS)}")
    return [f"{split}-{i}" for i in range(SPLITS[split][0])]


def scene_seed(name: str) -> int:
    """The seed of a suite scene: its split's offset + its index."""
    parsed = parse_name(name)
    if parsed is None:
        raise ValueError(
            f"{name!r} is not a suite scene; names are {', '.join(f'{s}-<0..{n - 1}>' for s, (n, _) in SPLITS.items())}"
        )
    return SPLITS[parsed[0]][1] + parsed[1]


def episode_steps(name: str) -> int | None:
    """The default episode length of a suite scene's split (``EPISODE_STEPS``), None when it has none."""
    parsed = parse_name(name)
    return None if parsed is None else EPISODE_STEPS.get(parsed[0])


def scene_specs(name: str) -> list[dict[str, Any]]:
    """The object specs (a new list of new dicts) of a suite scene, e.g. ``scene_specs("proc-test-3")``."""
    seed = scene_seed(name)
    parsed = parse_name(name)
    return json.loads(_generated(seed, parsed is not None and parsed[0] in CLUTTER))


@functools.lru_cache(maxsize=4096)
def _generated(seed: int, clutter: bool = False) -> str:
    return json.dumps(generate_clutter(seed) if clutter else generate(seed))


# ---------------------------------------------------------------- the generator
def _u(rng: np.random.Generator, lo: float, hi: float) -> float:
    return round(float(rng.uniform(lo, hi)), 4)


def _colour(rng: np.random.Generator, sticker: bool = False) -> tuple[str, list[float]]:
    if rng.random() < 0.3:
        names = [n for n in LOOKALIKES if not (sticker and n == "tan")]
        name = names[int(rng.integers(len(names)))]
        base = LOOKALIKES[name]
    else:
        name = list(_PALETTE)[int(rng.integers(len(_PALETTE)))]
        base = _PALETTE[name]
    rgb = np.clip(np.asarray(base) + rng.uniform(-0.03, 0.03, 3), 0.0, 1.0)
    return name, [*(round(float(v), 4) for v in rgb), 1.0]


def _pick(rng: np.random.Generator, options: dict[str, float]) -> str:
    keys = list(options)
    return keys[int(rng.choice(len(keys), p=list(options.values())))]


def _movable(rng: np.random.Generator) -> dict[str, Any]:
    shape = _pick(rng, {"box": 0.4, "cylinder": 0.25, "sphere": 0.2, "truck": 0.15})
    colour, rgba = _colour(rng)
    spec: dict[str, Any] = {"shape": shape, "rgba": rgba, "kind": "movable"}
    if shape == "box":
        spec.update(size=[_u(rng, 0.02, 0.04), _u(rng, 0.02, 0.04), _u(rng, 0.02, 0.045)], yaw=_u(rng, -1.5708, 1.5708))
        spec.update(mass=_u(rng, 0.08, 0.25))
    elif shape == "cylinder":
        spec.update(size=[_u(rng, 0.02, 0.04), _u(rng, 0.04, 0.10)], mass=_u(rng, 0.08, 0.25))
    elif shape == "sphere":
        spec.update(size=[_u(rng, 0.025, 0.04)], mass=_u(rng, 0.05, 0.12))
    else:
        s = float(rng.uniform(0.85, 1.1))
        spec.update(size=[round(0.065 * s, 4), round(0.035 * s, 4), round(0.04 * s, 4)], yaw=_u(rng, -3.1416, 3.1416))
        spec.update(mass=_u(rng, 0.15, 0.3))
    noun = {"sphere": "ball"}.get(shape, shape)
    return {"name": f"{colour} {noun}", **spec}


def _fixed(rng: np.random.Generator, post: bool | None = None) -> dict[str, Any]:
    """A fixed block or post (``post``: which; None: one of them, 0.5 each)."""
    colour, rgba = _colour(rng)
    if (rng.random() < 0.5) if post is None else not post:
        size = [_u(rng, 0.025, 0.05), _u(rng, 0.025, 0.05), _u(rng, 0.025, 0.06)]
        return {
            "name": f"{colour} block (fixed)",
            "shape": "box",
            "size": size,
            "rgba": rgba,
            "kind": "fixed",
            "yaw": _u(rng, -1.5708, 1.5708),
        }
    size = [_u(rng, 0.02, 0.035), _u(rng, 0.08, 0.12)]
    return {"name": f"{colour} post (fixed)", "shape": "cylinder", "size": size, "rgba": rgba, "kind": "fixed"}


def _sticker(rng: np.random.Generator) -> dict[str, Any]:
    colour, rgba = _colour(rng, sticker=True)
    if rng.random() < 0.6:
        size = [_u(rng, 0.025, 0.04) for _ in range(3)]
        return {
            "name": f"{colour} box sticker",
            "shape": "box",
            "size": size,
            "rgba": rgba,
            "kind": "sticker",
            "yaw": _u(rng, -1.5708, 1.5708),
        }
    return {
        "name": f"{colour} disc sticker",
        "shape": "cylinder",
        "size": [_u(rng, 0.025, 0.045), 0.01],
        "rgba": rgba,
        "kind": "sticker",
    }


def _chain(rng: np.random.Generator, room: int, number: int, size: int | None = None) -> list[dict[str, Any]]:
    """Chain ``number``: ``size`` members (None: 3 with probability 0.3 when ``room`` >= 3, else 2)."""
    n = size if size is not None else 3 if room >= 3 and rng.random() < 0.3 else 2
    boxes = rng.random() < 0.75
    theta = _u(rng, -0.35, 0.35)
    direction = np.array([-math.sin(theta), math.cos(theta)])
    members, along, prev = [], 0.0, None
    for _ in range(n):
        colour, rgba = _colour(rng)
        half = _u(rng, 0.022, 0.032)
        if prev is not None:
            along += prev + half + CHAIN_GAP
        prev = half
        spec: dict[str, Any] = {
            "shape": "box" if boxes else "cylinder",
            "rgba": rgba,
            "kind": "movable",
            "mass": _u(rng, 0.08, 0.2),
        }
        if boxes:
            spec.update(size=[half, half, _u(rng, 0.02, 0.04)], yaw=theta)
        else:
            spec.update(size=[half, _u(rng, 0.05, 0.09)])
        members.append(({"name": f"{colour} {spec['shape']} (chain {number})", **spec}, along))
    middle = along / 2
    return [{**m, "xy": list(direction * (a - middle))} for m, a in members]


def _try_scene(rng: np.random.Generator) -> list[dict[str, Any]] | None:
    n = int(rng.integers(2, 6))
    placed: list[dict[str, Any]] = []
    bodies: list[Body] = []
    chains = failures = 0
    while len(placed) < n and failures < 40:
        item = _pick(rng, {"movable": 0.5, "fixed": 0.2, "sticker": 0.15, "chain": 0.15})
        if item == "chain" and n - len(placed) >= 2:
            group = _chain(rng, n - len(placed), chains + 1)
        else:
            group = [
                {
                    **{"movable": _movable, "fixed": _fixed, "sticker": _sticker}.get(item, _movable)(rng),
                    "xy": [0.0, 0.0],
                }
            ]
        done = _place(rng, group, bodies)
        if done is not None:
            placed, bodies = placed + done[0], bodies + done[1]
            chains += len(group) > 1
        else:
            failures += 1
    if len(placed) < n or not any(s["kind"] == "movable" for s in placed):
        return None
    _number_repeats(placed)
    return placed


def generate(seed: int) -> list[dict[str, Any]]:
    """The specs of the suite scene with this seed (a pure function of ``seed``; see the module docstring)."""
    rng = np.random.default_rng([ROOT_ENTROPY, int(seed)])
    for _ in range(200):
        specs = _try_scene(rng)
        if specs is not None:
            return specs
    raise RuntimeError(f"no suite scene found for seed {seed} in 200 attempts")  # pragma: no cover


# ---------------------------------------------------------------- clutter
def _table_print(rng: np.random.Generator) -> dict[str, Any]:
    """A table-tone print: a box or disc sticker in the table's colour made lighter or darker."""
    sign = 1.0 if rng.random() < 0.5 else -1.0
    shift = sign * rng.uniform(0.06, 0.12, 3)
    rgba = [*(round(float(v), 4) for v in np.clip(np.asarray(TABLE_RGBA[:3]) + shift, 0.0, 1.0)), 1.0]
    if rng.random() < 0.6:
        size = [_u(rng, 0.025, 0.04) for _ in range(3)]
        return {
            "name": "table-tone box sticker",
            "shape": "box",
            "size": size,
            "rgba": rgba,
            "kind": "sticker",
            "yaw": _u(rng, -1.5708, 1.5708),
        }
    return {
        "name": "table-tone disc sticker",
        "shape": "cylinder",
        "size": [_u(rng, 0.025, 0.045), 0.01],
        "rgba": rgba,
        "kind": "sticker",
    }


def _distractor(rng: np.random.Generator) -> dict[str, Any]:
    what = _pick(rng, {"post": 0.35, "block": 0.15, "sticker": 0.3, "print": 0.2})
    if what in ("post", "block"):
        return _fixed(rng, post=what == "post")
    return _sticker(rng) if what == "sticker" else _table_print(rng)


def _place(
    rng: np.random.Generator, group: list[dict[str, Any]], bodies: list[Body]
) -> tuple[list[dict[str, Any]], list[Body]] | None:
    """The group (members' ``xy`` relative to its centre) placed where the layout with ``bodies`` passes
    the checks, in at most 30 draws of its centre; None if none passed."""
    for _ in range(30):
        ox, oy = (
            rng.uniform(OBJECT_AREA[0][0], OBJECT_AREA[0][1]),
            rng.uniform(OBJECT_AREA[1][0], OBJECT_AREA[1][1]),
        )
        cand = [{**g, "xy": [round(float(ox + g["xy"][0]), 4), round(float(oy + g["xy"][1]), 4)]} for g in group]
        if not all(
            OBJECT_AREA[0][0] <= c["xy"][0] <= OBJECT_AREA[0][1]
            and OBJECT_AREA[1][0] <= c["xy"][1] <= OBJECT_AREA[1][1]
            for c in cand
        ):
            continue
        new = [Body(s) for s in validate_scene(cand)]
        if not problems_of(bodies + new, require_movable=False):
            return cand, new
    return None


def _try_clutter(rng: np.random.Generator, n: int) -> list[dict[str, Any]] | None:
    n_distractors = int(rng.integers(math.ceil(n / 3), n // 2 + 1))
    movable = n - n_distractors
    first = 3 if movable >= 4 and rng.random() < 0.3 else 2
    chains = [first]
    if movable - first >= 4 and rng.random() < 0.4:
        chains.append(2)
    singles = ["movable"] * (movable - sum(chains)) + ["distractor"] * n_distractors
    order = [singles[int(k)] for k in rng.permutation(len(singles))]
    placed: list[dict[str, Any]] = []
    bodies: list[Body] = []
    failures = 0
    items: list[tuple[str, int]] = [("chain", size) for size in chains] + [(kind, 1) for kind in order]
    for number, (kind, size) in enumerate(items, start=1):
        while True:
            if kind == "chain":
                group = _chain(rng, size, number, size)
            else:
                group = [{**(_movable(rng) if kind == "movable" else _distractor(rng)), "xy": [0.0, 0.0]}]
            done = _place(rng, group, bodies)
            if done is not None:
                placed, bodies = placed + done[0], bodies + done[1]
                break
            failures += 1
            if failures >= 40:
                return None
    _number_repeats(placed)
    return placed


def _number_repeats(placed: list[dict[str, Any]]) -> None:
    seen: dict[str, int] = {}
    for s in placed:  # "red box", "red box 2", "red box 2 (chain 1)": the number before the remark
        seen[s["name"]] = count = seen.get(s["name"], 0) + 1
        if count > 1:
            base, sep, remark = s["name"].partition(" (")
            s["name"] = f"{base} {count}{sep}{remark}"


def generate_clutter(seed: int) -> list[dict[str, Any]]:
    """The specs of the cluttered suite scene with this seed (a pure function of ``seed``; module docstring,
    "Clutter")."""
    rng = np.random.default_rng([ROOT_ENTROPY, int(seed)])
    n = int(rng.integers(7, 11))  # drawn once: a scene redrawn keeps its number of objects
    for _ in range(200):
        specs = _try_clutter(rng, n)
        if specs is not None:
            return specs
    raise RuntimeError(f"no cluttered suite scene found for seed {seed} in 200 attempts")  # pragma: no cover
