"""``results.md``: the paper's Fig. 7 table beside ours, the one-frame-a-second figures, shortfalls in words.

Reads the ``results.json`` dict that ``report.aggregate`` makes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from selfdisc_gym.agents.evaluation.metrics import LEVELS
from selfdisc_gym.agents.evaluation.report import LEVEL_TITLES, PAPER


def _f(x: float | None, nd: int = 1) -> str:
    return "n/a" if x is None else f"{x:.{nd}f}"


def _ms(m: float | None, sd: float | None, nd: int = 1) -> str:
    return "n/a" if m is None else f"{m:.{nd}f} ± {_f(sd, nd)}"


def _row(fig: Mapping[str, Any], row: str, nd: int = 1) -> str:
    cols = ("self", "out", "unknown") if row == "self" else ("out", "self", "unknown")
    return " / ".join(_ms(fig[row][c], fig["spread"][row][c], nd) for c in cols)


def _paper_row(p: Mapping[str, Any], row: str) -> str:
    cols = ("self", "out", "unknown") if row == "self" else ("out", "self", "unknown")
    return " / ".join(f"{p[row][c]:.2f}" for c in cols)


def _persistence(p: Mapping[str, Any] | None) -> str:
    """The persistence paragraph (metrics.py, "Persistence")."""
    if not p or p.get("share") is None:
        return "Persistence: no discovered object was in view after its discovery."
    return (
        f"Persistence: in {100 * p['share']:.1f} % of the {p['frames']} frames in which a discovered object was "
        "mostly in view after its discovery (the paper scenes' runs and every proc-test run), at least half "
        "of its attended pixels read P(usable) > 0.5 in the usable map."
    )


def markdown(results: Mapping[str, Any], command: str, figures: Sequence[str], notes: str = "", *, rate: int) -> str:
    """results.md: the Fig. 7 table, ours beside the paper's, the 1 Hz figure, shortfalls in words.
    ``rate``: the runs' control steps per second (their records' ``sample_every``)."""
    s = results["settings"]
    L = results["layers"]
    lines = [
        "# Results: the paper's experiments in simulation",
        "",
        f"Made by `{command}` ({s['n_runs_paper']} runs of the {_which(s['scenes'])} scenes: scenes {', '.join(s['scenes'])}; "
        f"seeds {', '.join(map(str, s['seeds']))}; {s['steps']} steps = {s['steps'] / rate:.0f} s at {rate} Hz per "
        f"run; policy `{s['policies'][0]}`; the environment's default noise).",
        "",
        "Scoring (declared in `agents/evaluation/metrics.py` and `agents/evaluation/report.py`): ground truth is the renderer's "
        "segmentation (robot = self, everything else = out); a pixel is self where P(S) > 0.6, out where "
        "P(S) < 0.4, unknown otherwise. Rows are % of each true class; out row's first column is the "
        "correct-out share. E = tp/(tp+fp+fn) on self, unknown counted as not self. Protoobject level: the "
        "pixels of the working-memory masks take their protoobject's class by its P(self); only attended "
        "pixels are scored (coverage below). Figures are means over runs ± the standard deviation over runs; "
        "E's frame-level standard deviation (the paper's ±) in brackets.",
        "",
        "## Fig. 7, every frame",
        "",
    ]
    lines += _table(L)
    lines += ["", "## Fig. 7, one frame per second (every 30th step, the paper's sampling)", ""]
    lines += _table({lvl: L[lvl]["per_second"] for lvl in LEVELS})
    lines += [
        "",
        "## Per scene (means over the scene's runs; correct shares %, self row / out row)",
        "",
        "| scene | visual field | with top-down | protoobject | E top-down mov / still | discovered | false |",
        "|---|---|---|---|---|---|---|",
    ]
    for scene, row in results["per_scene"].items():
        lines.append(_diag_row(scene, row))
    lines += [
        "",
        "## Per seed (means over the seed's runs; a tuning on one seed is checked on the others)",
        "",
        "| seed | visual field | with top-down | protoobject | E top-down mov / still | discovered | false |",
        "|---|---|---|---|---|---|---|",
    ]
    for seed, row in results["per_seed"].items():
        lines.append(_diag_row(seed, row))
    cov = L["protoobject"]["coverage"]
    lines += [
        "",
        f"Protoobject-level coverage: {_f(cov['self'])} % of true self pixels and {_f(cov['out'])} % of "
        "true out pixels lie under a working-memory mask; the rest is not scored at that level. "
        "Filling the unattended pixels from the top-down map instead gives self row "
        f"{_row(L['protoobject']['filled_from_top_down'], 'self')}, out row "
        f"{_row(L['protoobject']['filled_from_top_down'], 'out')} (every frame).",
        "",
    ]
    d = results["discovery"]
    pd = PAPER["discovery"]
    lines += [
        "## Object discovery",
        "",
        f"Discovered {d['discovered']} of {d['total']} usable objects ({_f(100 * d['rate'] if d['rate'] is not None else None)} %; "
        f"paper: {pd['discovered']} of {pd['total']}, {100 * pd['rate']:.2f} %), false discoveries: {d['false']} "
        f"(distinct wrong labels per run; {d['false_protoobjects']} protoobjects in all; paper: 0). A usable "
        "object is discovered when a protoobject matched to it (plurality of its mask pixels in the "
        "segmentation) passes P(usable) > 0.5; a protoobject matched to a fixed object, a sticker, the "
        "background or the robot passing 0.5 is a false discovery.",
        "",
        _persistence(results.get("persistence")),
        "",
        "| scene | seed | discovered | false | steps to all | AUDC |",
        "|---|---|---|---|---|---|",
    ]
    for r in d["per_run"]:
        lines.append(
            f"| {r['scene']} | {r['seed']} | {r['discovered']} of {r['total']} | "
            f"{', '.join(r['false']) or '-'} | {r['steps_to_all'] if r['steps_to_all'] is not None else 'never'} | "
            f"{_f(r.get('audc'), 3)} |"
        )
    g = d["diagnosis"]
    fb = ", ".join(
        f"{n} on {'the ' if w in ('robot', 'background') else 'a '}{w}{'' if w in ('robot', 'background') else ' object'}"
        for w, n in g["false_by_what"].items()
        if n
    )
    lines += [
        "",
        f"Diagnosis: the arm touched {g['usable_touched']} of the {d['total']} usable objects at least once "
        f"(ground-truth contacts); {g['discovered_of_touched']} of those were discovered, and "
        f"{g['discovered_untouched']} discovered without the arm touching them (moved by another object). "
        f"False discoveries by what the protoobject was matched to: {fb or 'none'}.",
    ]
    ill = results["illusion"]
    lines += ["", "## Illusion scene", ""]
    if ill is None:
        lines.append("Not run (`--no-illusion`).")
    else:
        lines.append(
            f"Truck usable: {'yes' if ill['truck_usable'] else 'no'} (paper: yes); sticker usable: "
            f"{'yes' if ill['sticker_usable'] else 'no'} (paper: no)."
        )
        for r in ill["runs"]:
            lines.append(
                f"- seed {r['seed']}: truck {'discovered at step ' + str(r['truck_step']) if r['truck_usable'] else 'not discovered'}; "
                f"sticker {'passed 0.5 (false)' if r['sticker_usable'] else 'stayed below 0.5'}; "
                f"false discoveries: {', '.join(r['false']) or 'none'}"
            )
    lines += [
        "",
        "## Policies (same scenes and seeds)",
        "",
        "| policy | discovery rate | median steps to all | AUDC | false | self / out correct % (top-down) | "
        "E top-down mov / still | runs |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, p in results["policies"].items():
        med = "never (over half the runs)" if p["median_steps_to_all"] is None else f"{p['median_steps_to_all']:.0f}"
        td = p["perception"]["top_down"]
        lines.append(
            f"| {name} | {_f(100 * p['discovery_rate'] if p['discovery_rate'] is not None else None)} % "
            f"({p['discovered']} of {p['total']}) | {med} | {_f(p.get('audc'), 3)} | {p['false']} | {_f(td['self_correct'])} / "
            f"{_f(td['out_correct'])} | {_f(td['E_moving'], 3)} / {_f(td['E_still'], 3)} | {p['runs']} |"
        )
    lines += _suites(results.get("suites", {}), s.get("suites", {}), s.get("suite_steps", {}))
    lines += ["", "## Against the paper's figures", ""]
    short = []
    for key, t in results["targets"].items():
        ok = "met" if t["met"] else "SHORT"
        lines.append(f"- {key}: ours {_fmt(t['ours'])}, paper {_fmt(t['paper'])}: {ok}")
        if not t["met"]:
            short.append(key)
    lines.append("")
    if short:
        lines.append(
            f"Falls short of the paper on {len(short)} figure(s): {', '.join(short)}. These are measured "
            "with the default noise and are not tuned to pass."
        )
    else:
        lines.append("Every figure reaches the paper's.")
    tm = results["timings"]
    lines += [
        "",
        "## Timings",
        "",
        f"{tm['runs']} runs, {tm['run_wall_s_total']} s of run time in all, median {tm['run_wall_s_median']} s "
        f"per run, median {tm['steps_per_s_median']} wrapped steps per second (environment + perception + "
        "policy + scoring).",
    ]
    if "eval_wall_s" in s:
        resumed = s.get("resumed_runs", 0)
        lines.append(
            f"Wall time of this invocation: {s['eval_wall_s']:.0f} s"
            + (
                f" ({resumed} of {s.get('planned_runs', tm['runs'])} runs loaded from OUT/runs by `--resume`, not re-run)."
                if resumed
                else "."
            )
        )
    if figures:
        lines += ["", "## Figures", ""]
        lines += [f"![{f}](figures/{f})" for f in figures]
    if notes.strip():
        lines += ["", "## Notes (written by hand after the run, appended by `--notes`)", "", notes.strip()]
    return "\n".join(lines) + "\n"


def _which(scenes: Sequence[str]) -> str:
    """ "paper" when every main scene is a paper scene, else "main" (the sections below are over them)."""
    return "paper" if all(str(sc).startswith("paper-") for sc in scenes) else "main"


def _suites(
    suites: Mapping[str, Any], names: Mapping[str, Sequence[str]], steps: Mapping[str, Sequence[int]] | None = None
) -> list[str]:
    """One table per suite: per policy, discovered of usable, false by kind, median steps to all, AUDC;
    the heading names its first scenes and, when known, its runs' steps."""
    if not suites:
        return []
    lines = [
        "",
        "## Suites",
        "",
        "Per suite and policy, pooled over its runs: usable objects discovered, false discoveries (distinct "
        "wrong labels per run) by what they were matched to, and the median steps to discover every usable "
        "object (a run that never did counts as infinitely long; 'never' when half the runs or more never did), "
        "and the AUDC, the mean over runs of the area under the discovery curve (the mean over a run's steps of "
        "the share of its usable objects discovered so far; `agents/evaluation/metrics.py`).",
    ]
    for suite, per in suites.items():
        scenes = names.get(suite, [])
        shown = ", ".join(scenes[:3]) + (f", ... ({len(scenes)} scenes)" if len(scenes) > 3 else "")
        per_run = (steps or {}).get(suite)
        if per_run:
            shown += ("; " if shown else "") + " or ".join(f"{n:,}" for n in per_run) + " steps a run"
        lines += [
            "",
            f"### {suite}" + (f" ({shown})" if shown else ""),
            "",
            "| policy | discovered | rate | false | robot / background / fixed / sticker | median steps to all | AUDC "
            "| runs |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for name, f in per.items():
            kinds = " / ".join(str(f["false_by_kind"].get(k, 0)) for k in ("robot", "background", "fixed", "sticker"))
            med = "never" if f["median_steps_to_all"] is None else f"{f['median_steps_to_all']:.0f}"
            rate = _f(100 * f["discovery_rate"] if f["discovery_rate"] is not None else None)
            lines.append(
                f"| {name} | {f['discovered']} of {f['usable']} | {rate} % | {f['false']} | {kinds} | {med} | "
                f"{_f(f.get('audc'), 3)} | {f['runs']} |"
            )
    return lines


def _diag_row(name: str, row: Mapping[str, Any]) -> str:
    cells = [f"{_f(row[lvl]['self_correct'])} / {_f(row[lvl]['out_correct'])}" for lvl in LEVELS]
    return (
        f"| {name} | {' | '.join(cells)} | {_f(row['top_down']['E_moving'], 3)} / "
        f"{_f(row['top_down']['E_still'], 3)} | {row['discovered']} of {row['total']} | {row['false']} |"
    )


def _fmt(x: Any) -> str:
    if isinstance(x, bool) or x is None:
        return str(x)
    if isinstance(x, float):
        return f"{x:.3f}" if x <= 1.0 else f"{x:.2f}"
    return str(x)


def _table(L: Mapping[str, Any]) -> list[str]:
    lines = [
        "| level | row | ours: correct / wrong / unknown % | paper | E moving (ours) | E still (ours) | E paper mov / still |",
        "|---|---|---|---|---|---|---|",
    ]
    for lvl in LEVELS:
        fig, p = L[lvl], PAPER[lvl]
        if "E_moving" in fig:
            em = f"{_ms(fig['E_moving'], fig['spread']['E_moving'], 3)} [{_f(fig['E_moving_frame_sd'], 3)}]"
            es = f"{_ms(fig['E_still'], fig['spread']['E_still'], 3)} [{_f(fig['E_still_frame_sd'], 3)}]"
            ep = f"{p['E_moving']:.3f} ± {p['E_moving_sd']:.3f} / {p['E_still']:.3f} ± {p['E_still_sd']:.3f}"
        else:
            em = es = ep = "-"
        lines.append(
            f"| {LEVEL_TITLES[lvl]} | self (self / out / unknown) | {_row(fig, 'self')} | "
            f"{_paper_row(p, 'self')} | {em} | {es} | {ep} |"
        )
        lines.append(f"| | out (out / self / unknown) | {_row(fig, 'out')} | {_paper_row(p, 'out')} | | | |")
    return lines
