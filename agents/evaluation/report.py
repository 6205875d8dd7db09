"""From scored runs to ``results.json`` (``markdown.py`` writes ``results.md`` from it).

Aggregation (declared): a run is one (scene, seed, policy) episode. Confusion rows are pooled over the
frames of a run, then averaged over runs (the paper: "mean values for all experiments"); E is averaged
over the frames of a run with the arm moving (resp. still), then over runs. The spread is the standard
deviation over runs; the frame-level standard deviation of E (the paper's "±") is reported beside it.
Every figure is given for all frames and for one frame per second (every ``sample_every``-th step: 30
at 30 Hz), the paper's sampling. Discovery counts usable objects over the paper scenes' runs; illusion flags come from the
illusion scene's runs (truck usable in every run, sticker usable in any). The "suites" section
(`suite_figures`) pools each suite's runs per policy: usable objects discovered, false discoveries by
what they were matched to, and the median steps to discover all, a run that never found all counting as
infinitely long (null when more than half never did).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np
from selfdisc_gym.agents import storage
from selfdisc_gym.agents.evaluation.metrics import LEVELS, audc_of_runs, confusion_rows, record_audc

#: the paper's Fig. 7 (naive motion, 10 experiments); scored as evaluation/metrics.py declares
PAPER: dict[str, Any] = {
    "visual_field": {
        "self": {"self": 60.59, "out": 12.96, "unknown": 26.45},
        "out": {"out": 94.26, "self": 1.10, "unknown": 4.64},
        "E_moving": 0.595,
        "E_moving_sd": 0.107,
        "E_still": 0.483,
        "E_still_sd": 0.083,
    },
    "top_down": {
        "self": {"self": 74.87, "out": 2.11, "unknown": 23.02},
        "out": {"out": 92.0, "self": 2.12, "unknown": 5.88},
        "E_moving": 0.615,
        "E_moving_sd": 0.096,
        "E_still": 0.513,
        "E_still_sd": 0.116,
    },
    "protoobject": {
        "self": {"self": 81.9, "out": 11.9, "unknown": 6.1},
        "out": {"out": 74.3, "self": 20.8, "unknown": 4.8},
    },
    "discovery": {"discovered": 12, "total": 13, "rate": 12 / 13, "false": 0},
}
LEVEL_TITLES = {"visual_field": "visual field", "top_down": "with top-down", "protoobject": "protoobject"}


def _mean_sd(values: Iterable[float | None]) -> tuple[float | None, float | None, int]:
    v = np.array([x for x in values if x is not None], np.float64)
    if v.size == 0:
        return None, None, 0
    sd = float(v.std(ddof=1)) if v.size > 1 else 0.0
    return float(v.mean()), sd, int(v.size)


def _e_of_run(rec: Mapping[str, Any], lvl: str, moving: bool, sampled: bool) -> tuple[float | None, list[float]]:
    es = rec["E"][lvl]
    idx = rec["sampled_index"] if sampled else range(len(es))
    vals = [es[i] for i in idx if rec["arm_moving"][i] == moving and es[i] is not None]
    return (float(np.mean(vals)) if vals else None), vals


def _level_figures(records: Sequence[Mapping[str, Any]], lvl: str, sampled: bool) -> dict[str, Any]:
    key = "counts_1hz" if sampled else "counts"
    per_run = [confusion_rows(np.array(r["levels"][lvl][key])) for r in records]
    out: dict[str, Any] = {}
    spread: dict[str, Any] = {}
    for row in ("self", "out"):
        out[row], spread[row] = {}, {}
        for col in ("self", "out", "unknown") if row == "self" else ("out", "self", "unknown"):
            m, sd, _ = _mean_sd(pr[row][col] for pr in per_run)
            out[row][col], spread[row][col] = m, sd
    if lvl in records[0]["E"]:
        for moving, name in ((True, "E_moving"), (False, "E_still")):
            run_means, frames = [], []
            for r in records:
                m, vals = _e_of_run(r, lvl, moving, sampled)
                run_means.append(m)
                frames.extend(vals)
            m, sd, n = _mean_sd(run_means)
            out[name], spread[name] = m, sd
            out[name + "_frame_sd"] = float(np.std(frames)) if frames else None
            out[name + "_frames"] = len(frames)
    out["spread"] = spread
    return out


def aggregate(
    records: Sequence[Mapping[str, Any]],
    illusion: Sequence[Mapping[str, Any]],
    by_policy: Mapping[str, Sequence[Mapping[str, Any]]],
    settings: Mapping[str, Any],
    *,
    suites: Mapping[str, Mapping[str, Sequence[Mapping[str, Any]]]] | None = None,
) -> dict[str, Any]:
    """results.json: docs/ARCHITECTURE.md's keys (layers, discovery, illusion, policies, suites) plus the
    extensions. ``suites``: suite -> policy -> its runs (None: no "suites" figures, an empty section)."""
    if not records:
        raise ValueError("records: expected at least one scored run of the paper scenes")
    layers: dict[str, Any] = {}
    for lvl in LEVELS:
        fig = _level_figures(records, lvl, sampled=False)
        fig["per_second"] = _level_figures(records, lvl, sampled=True)
        layers[lvl] = fig
    tot_self = sum(r["true_pixels"]["self"] for r in records)
    tot_out = sum(r["true_pixels"]["out"] for r in records)
    att = np.sum([np.array(r["levels"]["protoobject"]["counts"]) for r in records], axis=0)
    filled = _level_figures(records, "protoobject_filled", sampled=False)
    layers["protoobject"]["filled_from_top_down"] = {k: filled[k] for k in ("self", "out", "spread")}
    layers["protoobject"]["coverage"] = {
        "self": float(100 * att[0].sum() / tot_self) if tot_self else None,
        "out": float(100 * att[1].sum() / tot_out) if tot_out else None,
    }
    discovered = sum(r["discovered"] for r in records)
    total = sum(r["usable_total"] for r in records)
    per_run_rate = [r["discovered"] / r["usable_total"] for r in records if r["usable_total"]]
    discovery = {
        "discovered": int(discovered),
        "total": int(total),
        "rate": float(discovered / total) if total else None,
        "false": int(sum(len(r["false"]) for r in records)),
        "false_protoobjects": int(sum(r["false_protoobjects"] for r in records)),
        "rate_spread": _mean_sd(per_run_rate)[1],
        "audc": audc_of_runs(records),
        "diagnosis": discovery_diagnosis(records),
        "per_run": [
            {
                "scene": r["scene"],
                "seed": r["seed"],
                "discovered": r["discovered"],
                "total": r["usable_total"],
                "false": [f["what"] for f in r["false"]],
                "steps_to_all": r["steps_to_all"],
                "audc": record_audc(r),
            }
            for r in records
        ],
    }
    results: dict[str, Any] = {"layers": layers, "discovery": discovery, "illusion": illusion_flags(illusion)}
    # what stays learned: the paper scenes' runs and every run of the held-out procedural suite
    held_out = [r for rs in (suites or {}).get("proc-test", {}).values() for r in rs]
    results["persistence"] = persistence_figures([*records, *held_out])
    results["per_scene"] = per_scene(records)
    results["per_seed"] = per_scene(records, key="seed")
    results["policies"] = {name: policy_figures(recs) for name, recs in by_policy.items()}
    results["suites"] = {
        suite: {name: suite_figures(recs) for name, recs in per.items()} for suite, per in (suites or {}).items()
    }
    results["paper"] = PAPER
    results["targets"] = targets(results)
    wall = [r["timing"]["wall_s"] for rs in by_policy.values() for r in rs] + [r["timing"]["wall_s"] for r in illusion]
    sps = [r["timing"]["steps_per_s"] for rs in by_policy.values() for r in rs] + [
        r["timing"]["steps_per_s"] for r in illusion
    ]
    results["timings"] = {
        "runs": len(wall),  # the paper scenes and the illusion scene
        "run_wall_s_total": round(float(np.sum(wall)), 1),
        "run_wall_s_median": round(float(np.median(wall)), 2),
        "steps_per_s_median": round(float(np.median(sps)), 1),
    }
    results["settings"] = dict(settings)
    return results


#: what a false discovery can be matched to (docs/ARCHITECTURE.md's "suites": false_by_kind)
FALSE_KINDS = ("robot", "background", "fixed", "sticker")


def false_kind(record: Mapping[str, Any], label: int) -> str:
    """What the label of a false discovery in ``record`` is: an object's kind, else the robot (label 1) or
    the background."""
    kinds = {int(o["label"]): str(o["kind"]) for o in record["objects"]}
    return kinds.get(int(label), "robot" if int(label) == 1 else "background")


def persistence_figures(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """{"share", "frames"}: of the frames in which a discovered object was in view after its discovery,
    the share in which it read usable (metrics.py, "Persistence"); share None without such frames."""
    frames = sum(int(r["persistence"]["frames"]) for r in records)
    read = sum(int(r["persistence"]["read"]) for r in records)
    return {"share": float(read / frames) if frames else None, "frames": int(frames)}


def median_steps_to_all(records: Sequence[Mapping[str, Any]]) -> float | None:
    """Median over runs of the steps to discover every usable object, a run that never did counting as
    infinitely long: None when more than half never did (or there are no runs)."""
    steps = [np.inf if r["steps_to_all"] is None else r["steps_to_all"] for r in records]
    med = float(np.median(steps)) if steps else np.inf
    return None if not np.isfinite(med) else med


def suite_figures(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One policy's runs of one suite: discovered of usable, discovery_rate, false (distinct wrong labels
    per run) and false_by_kind, median_steps_to_all (`median_steps_to_all`), audc (the mean of the runs'
    area under the discovery curve, metrics.py), runs."""
    usable = sum(int(r["usable_total"]) for r in records)
    found = sum(int(r["discovered"]) for r in records)
    by_kind = dict.fromkeys(FALSE_KINDS, 0)
    for r in records:
        for f in r["false"]:
            kind = false_kind(r, f["label"])
            by_kind[kind] = by_kind.get(kind, 0) + 1
    return {
        "discovered": found,
        "usable": usable,
        "discovery_rate": float(found / usable) if usable else None,
        "false": int(sum(len(r["false"]) for r in records)),
        "false_by_kind": by_kind,
        "median_steps_to_all": median_steps_to_all(records),
        "audc": audc_of_runs(records),
        "persistence": persistence_figures(records),
        "runs": len(records),
        "scenes": len({str(r["scene"]) for r in records}),
    }


def discovery_diagnosis(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Which usable objects the arm touched at all (ground-truth contacts) and which of those were
    discovered; false discoveries by what they were matched to."""
    touched = found_touched = found_untouched = 0
    by_what = dict.fromkeys(FALSE_KINDS, 0)
    for r in records:
        contacts = {int(t) for step in r["traces"]["touching"] for t in step}
        for o in r["objects"]:
            if not o["usable"]:
                continue
            hit, found = int(o["label"]) in contacts, o["discovered_step"] is not None
            touched += hit
            found_touched += hit and found
            found_untouched += found and not hit
        for f in r["false"]:
            key = false_kind(r, f["label"])
            by_what[key] = by_what.get(key, 0) + 1
    return {
        "usable_touched": touched,
        "discovered_of_touched": found_touched,
        "discovered_untouched": found_untouched,
        "false_by_what": by_what,
    }


def per_scene(records: Sequence[Mapping[str, Any]], key: str = "scene") -> dict[str, Any]:
    """Correct shares and E (with top-down) per scene (or per ``key``, e.g. "seed"), averaged over
    its runs: the diagnosis, and the check on seeds a tuning did not see."""
    scenes: dict[str, list[Mapping[str, Any]]] = {}
    for r in records:
        scenes.setdefault(str(r[key]), []).append(r)
    out: dict[str, Any] = {}
    for scene, recs in scenes.items():
        row: dict[str, Any] = {}
        for lvl in LEVELS:
            rows = [confusion_rows(np.array(r["levels"][lvl]["counts"])) for r in recs]
            row[lvl] = {
                "self_correct": _mean_sd(x["self"]["self"] for x in rows)[0],
                "out_correct": _mean_sd(x["out"]["out"] for x in rows)[0],
            }
        for moving, name in ((True, "E_moving"), (False, "E_still")):
            row["top_down"][name] = _mean_sd(_e_of_run(r, "top_down", moving, False)[0] for r in recs)[0]
        row["discovered"] = int(sum(r["discovered"] for r in recs))
        row["total"] = int(sum(r["usable_total"] for r in recs))
        row["false"] = int(sum(len(r["false"]) for r in recs))
        row["runs"] = len(recs)
        out[scene] = row
    return out


def illusion_flags(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """truck_usable: the truck discovered in every illusion run; sticker_usable: passed 0.5 in any."""
    if not runs:
        return None
    truck, sticker, per = [], [], []
    for r in runs:
        t = [o for o in r["objects"] if "truck" in str(o["name"]).lower()]
        s = [o for o in r["objects"] if o["kind"] == "sticker"]
        t_ok = bool(t) and all(o["discovered_step"] is not None for o in t)
        s_bad = any(o["falsely_usable"] for o in s)
        truck.append(t_ok)
        sticker.append(s_bad)
        per.append(
            {
                "seed": r["seed"],
                "truck_usable": t_ok,
                "sticker_usable": s_bad,
                "truck_step": next((o["discovered_step"] for o in t), None),
                "false": [f["what"] for f in r["false"]],
            }
        )
    return {"truck_usable": all(truck), "sticker_usable": any(sticker), "runs": per}


def policy_figures(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """discovery_rate, median_steps_to_all (None if over half the runs never find all), audc (metrics.py), false."""
    total = sum(r["usable_total"] for r in records)
    found = sum(r["discovered"] for r in records)
    perception: dict[str, Any] = {}
    for lvl in LEVELS:
        fig = _level_figures(records, lvl, sampled=False)
        perception[lvl] = {"self_correct": fig["self"]["self"], "out_correct": fig["out"]["out"]}
        if "E_moving" in fig:
            perception[lvl].update(E_moving=fig["E_moving"], E_still=fig["E_still"])
    return {
        "discovery_rate": float(found / total) if total else None,
        "median_steps_to_all": median_steps_to_all(records),
        "audc": audc_of_runs(records),
        "false": int(sum(len(r["false"]) for r in records)),
        "persistence": persistence_figures(records),
        "runs": len(records),
        "discovered": int(found),
        "total": int(total),
        "perception": perception,
    }


def targets(results: Mapping[str, Any]) -> dict[str, Any]:
    """Each target of the issue against the paper's figure: ours, paper's, met."""
    t: dict[str, Any] = {}
    for lvl in LEVELS:
        ours, paper = results["layers"][lvl], PAPER[lvl]
        t[f"{lvl}.self_correct"] = _cmp(ours["self"]["self"], paper["self"]["self"])
        t[f"{lvl}.out_correct"] = _cmp(ours["out"]["out"], paper["out"]["out"])
    for name in ("E_moving", "E_still"):
        t[f"top_down.{name}"] = _cmp(results["layers"]["top_down"][name], PAPER["top_down"][name])
    d = results["discovery"]
    t["discovery.rate"] = _cmp(d["rate"], PAPER["discovery"]["rate"])
    t["discovery.no_false"] = {"ours": d["false"], "paper": 0, "met": d["false"] == 0}
    ill = results["illusion"]
    if ill is not None:
        t["illusion.truck_usable"] = {"ours": ill["truck_usable"], "paper": True, "met": ill["truck_usable"]}
        t["illusion.sticker_not_usable"] = {
            "ours": not ill["sticker_usable"],
            "paper": True,
            "met": not ill["sticker_usable"],
        }
    return t


def _cmp(ours: float | None, paper: float) -> dict[str, Any]:
    return {"ours": ours, "paper": paper, "met": ours is not None and ours >= paper}


def write_text(path: str, text: str) -> None:
    """Write ``text`` to ``path`` atomically (``agents/storage.py``: temporary file, fsync, rename)."""
    storage.write_text(path, text)


def write_json(path: str, results: Mapping[str, Any]) -> None:
    """``results`` as indented JSON (no NaN), written atomically."""
    write_text(path, json.dumps(results, indent=1, allow_nan=False) + "\n")
