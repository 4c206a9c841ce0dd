"""Table 1 and Table 2 in the paper's layout, as Markdown and CSV, and the plots."""

from __future__ import annotations

import csv
import io
from collections import Counter
from pathlib import Path
from statistics import mean

from heron.data_tables import data_table
from heron.io import atomic_target, write_atomic
from heron.metrics import below, fmt, oracle_beaten, summarize
from heron.metrics import paired as paired_stats

#: The paper's Table 4: MILP solve time, mean (max), per task and re-plan count k.
PAPER_TABLE2 = {
    "salad": ("4.33 (5.47)", "3.71 (4.50)", "3.56 (4.13)"),
    "baking": ("5.59 (6.94)", "5.29 (6.46)", "5.26 (6.24)"),
    "chicken": ("5.11 (6.33)", "4.75 (5.71)", "4.40 (5.17)"),
    "pasta": ("4.67 (5.70)", "4.55 (5.41)", "4.05 (4.79)"),
}


def title(task: str) -> str:
    return data_table("benchmarks/paper.yaml")["tasks"][task]["title"]


def table1(results: dict[tuple[str, str], list[dict]], tasks: list[str], methods: list[str], llm: str) -> str:
    """Markdown: per method, SR TR B TS TI, TI / oracle TI, B_time, TS_prim and churn per re-plan."""
    lines = []
    label = llm or "embedded (recipes + physics)"
    for i in range(0, len(tasks), 2):
        pair = tasks[i : i + 2]
        head = (
            "| Algorithm | LLM | "
            + " | ".join(
                f"{title(t)}: SR | TR | B | TS | TI | TI/oracle | B_time | TS_prim | churn" for t in pair
            )
            + " |"
        )
        lines += [head, "|" + "---|" * (2 + 9 * len(pair))]
        for m in methods:
            cells = []
            for t in pair:
                s = summarize(results.get((t, m), []))
                oracle = summarize(results.get((t, "oracle"), []))["TI"]
                ratio = s["TI"] / oracle if s["TI"] is not None and oracle else None
                cells += [fmt(s["SR"]), fmt(s["TR"]), fmt(s["B"]), fmt(s["TS"]), fmt(s["TI"]), fmt(ratio)]
                cells += [fmt(s["B_time"]), fmt(s["TS_prim"]), fmt(s["churn"])]
            lines.append(f"| {m} | {label} | " + " | ".join(cells) + " |")
        lines.append("")
    checklist = [
        "Checklist view (all sub-tasks done) beside the final-state SR:",
        "",
        "| task | method | SR (final state) | SR (checklist) | trials |",
        "|---|---|---|---|---|",
    ]
    for t in tasks:
        for m in methods:
            s = summarize(results.get((t, m), []))
            checklist.append(f"| {t} | {m} | {fmt(s['SR'])} | {fmt(s['SR_checklist'])} | {s['n']} |")
    return "\n".join(lines + checklist) + "\n"


def paired(results: dict[tuple[str, str], list[dict]], tasks: list[str], methods: list[str]) -> str:
    """HERON against each method, trial by trial (same seed): wins and mean TI difference, 95 % CI."""
    lines = [
        "| task | method | HERON wins / trials | both succeed | HERON - method TI [95 % CI] |",
        "|---|---|---|---|---|",
    ]
    excluded = 0
    for t in tasks:
        ours = results.get((t, "heron"), [])
        for m in methods:
            if m == "heron":
                continue
            p = paired_stats(ours, results.get((t, m), []))
            excluded += p["excluded"]
            lines.append(f"| {t} | {m} | {p['wins']}/{p['n']} | {p['both']} | {_diff(p)} |")
    return "\n".join([*lines, "", _excluded(excluded)]) + "\n"


def _excluded(count: int) -> str:
    """What the paired counts leave out: trials both methods failed compare nothing."""
    return f"Trials both methods failed are not counted (neither wins, ties nor losses): {count}."


def _diff(p: dict) -> str:
    if p["diff"] is None:
        return "-"
    if p["both"] < 2:  # no spread to take an interval from
        return f"{p['diff']:+.2f} [one trial: no interval]"
    return f"{p['diff']:+.2f} [{p['lo']:+.2f}, {p['hi']:+.2f}]"


def grid_table(cells: dict[tuple, list[dict]], methods: list[str], warm: int = 0) -> str:
    """One row per (task, team, kitchen): mean TI of each method, HERON vs LLaMAR-like trial by
    trial (wins / ties / losses), the baselines HERON's TI is not below (by the means and
    paired, `metrics.below`), HERON vs the oracle; then a line counting the cells."""
    keys = sorted({k[:3] for k in cells if k[3] == warm})
    groups = {key: {m: cells.get((*key, warm, m), []) for m in _all(methods)} for key in keys}
    return _cell_table(groups, ["task", "team", "kitchen"], methods)


def team_table(cells: dict[tuple, list[dict]], methods: list[str], warm: int = 0) -> str:
    """The grid by (task, team), as the issue's targets read: each method's trials of every
    kitchen pooled (kitchen by kitchen in the same order for every method, so the trials stay
    paired by seed), with the share of trials HERON wins against LLaMAR-like."""
    scenes = sorted({k[2] for k in cells if k[3] == warm})
    keys = sorted({(k[0], k[1]) for k in cells if k[3] == warm})
    groups = {
        key: {m: [r for sc in scenes for r in cells.get((*key, sc, warm, m), [])] for m in _all(methods)}
        for key in keys
    }
    return _cell_table(groups, ["task", "team"], methods, share=True)


def _all(methods: list[str]) -> list[str]:
    return list(dict.fromkeys([*methods, "heron", "llamar", "oracle"]))


def _cell_table(
    groups: dict[tuple, dict[str, list[dict]]], names: list[str], methods: list[str], share: bool = False
) -> str:
    """The rows of `grid_table` / `team_table`, one per group, and the line counting them."""
    baselines = [m for m in methods if m not in ("heron", "oracle")]
    head = [*names, *(f"{m} TI" for m in methods), "HERON vs llamar: wins / ties / losses"]
    head += ["wins"] * share + ["HERON - llamar [95 % CI]", "not below (means)", "not below (paired)"]
    head += ["HERON / oracle", "oracle beaten"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    count = Counter[str]()
    for key, of in groups.items():
        row = [*key, *(fmt(summarize(of[m])["TI"]) for m in methods)]
        ours = of["heron"]
        p = paired_stats(ours, of["llamar"])
        verdicts = {m: below(ours, of[m]) for m in baselines if of[m]}
        missed = [[m for m, v in verdicts.items() if not v[i]] for i in (0, 1)]
        count.update(kind for kind, names in zip(("means", "paired"), missed, strict=True) if not names)
        count["wins"] += p["wins"]
        count["trials"] += p["n"]
        count["excluded"] += p["excluded"]
        count["75"] += bool(p["n"]) and p["wins"] >= 0.75 * p["n"]
        beaten = oracle_beaten(ours, of["oracle"]) if of["oracle"] else []
        row.append(f"{p['wins']} / {p['ties']} / {p['losses']}")
        row += [f"{100 * p['wins'] / p['n']:.1f} %" if p["n"] else "-"] * share
        row += [_diff(p), *(", ".join(names) or "-" for names in missed)]
        row += [fmt(_oracle_ratio(ours, of["oracle"]), 4), str(len(beaten))]
        lines.append("| " + " | ".join(row) + " |")
    if groups and baselines:
        lines += [
            "",
            f"HERON's TI below every baseline's in {count['means']} of {len(groups)} cells by the means "
            f"(each method over its own successful trials, as the paper's TI) and in {count['paired']} "
            "paired (over the trials both succeed, HERON's SR no lower); "
            f"wins against llamar {count['wins']} of {count['trials']} trials"
            + (f", at least 75 % in {count['75']} of {len(groups)} cells." if share else "."),
            _excluded(count["excluded"]),
        ]
    return "\n".join(lines) + "\n"


def _oracle_ratio(ours: list[dict], oracle: list[dict]) -> float | None:
    """Mean over trials where both succeed of HERON TI / oracle TI."""
    pairs = [(a, o) for a, o in zip(ours, oracle, strict=False) if a["success"] and o["success"]]
    return mean(a["final_makespan"] / o["final_makespan"] for a, o in pairs) if pairs else None


def estimation_table(cells: dict[tuple, list[dict]], methods: list[str]) -> str:
    """MAPE of each method's duration estimates per team and warm-up, at t = 0 and after two tasks."""
    lines = [
        "| team | warm-up trials | method | MAPE t=0 | MAPE after 2 tasks per agent |",
        "|---|---|---|---|---|",
    ]
    for team, warm in sorted({(k[1], k[3]) for k in cells}):
        for m in methods:
            rs = [r for k, v in cells.items() if (k[1], k[3], k[4]) == (team, warm, m) for r in v]
            if rs:
                s = summarize(rs)
                lines.append(f"| {team} | {warm} | {m} | {_pct(s['MAPE0'])} | {_pct(s['MAPE2'])} |")
    return "\n".join(lines) + "\n"


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{100 * value:.1f} %"


def oracle_bugs(cells: dict[tuple, list[dict]], methods: list[str]) -> list[str]:
    """Every trial where a method beat the full-knowledge oracle: each one is a bug to report,
    unless the oracle's own plan was cut short by the solver's wall-clock guard (CP-SAT got
    too little CPU to reach its deterministic limit), which is said instead; then a line
    counting every trial with such a cut solve, by method."""
    out = []
    for (task, team, scene, warm, m), rs in sorted(cells.items()):
        if m == "oracle" or m not in methods:
            continue
        for i in oracle_beaten(rs, cells.get((task, team, scene, warm, "oracle"), [])):
            oracle = cells[task, team, scene, warm, "oracle"][i]
            where = f"on {task} {team} {scene} warm={warm} trial {i}: "
            times = f"{rs[i]['final_makespan']:.2f} s < {oracle['final_makespan']:.2f} s"
            if oracle.get("cut_by_guard"):
                out.append(
                    f"NOT CHECKED: {m} beat the oracle {where}{times}, but the oracle's plan was cut "
                    "by the solver's wall-clock guard (a loaded machine); rerun with fewer --workers"
                )
                continue
            failed = "" if oracle["success"] else " (the oracle failed)"
            out.append(f"BUG: {m} beat the oracle {where}{times}{failed}")
    cut = Counter(key[-1] for key, rs in cells.items() for r in rs if r.get("cut_by_guard"))
    if cut:
        counts = ", ".join(f"{m} {cut[m]}" for m in methods if cut[m])
        out.append(f"Trials with a solve cut by the wall-clock guard (may differ from run to run): {counts}")
    return out


def failed_cells(cells: dict[tuple, list[dict]]) -> list[str]:
    """A line per cell in which no trial of the oracle (else of HERON) succeeded, with the
    first reason: the team cannot make the dish there, which a bare SR of 0 does not say."""
    out = []
    for task, team, scene, warm in sorted({k[:4] for k in cells}):
        for m in ("oracle", "heron"):
            rs = cells.get((task, team, scene, warm, m))
            if rs:
                break
        else:
            continue
        if any(r["success"] for r in rs):
            continue
        first = rs[0]
        why = (first.get("failures") or first.get("violations") or first.get("questions") or [""])[0]
        unmet = ", ".join(first.get("unmet_conditions", []))
        reason = why or (f"{unmet} not reached" if unmet else "see the trials' failures")
        out.append(f"NO SUCCESS: {m} failed every trial of {task} {team} {scene} warm={warm}: {reason}")
    return out


def table2(results: dict[tuple[str, str], list[dict]], tasks: list[str]) -> str:
    """Markdown: HERON's measured re-planning solve times, mean (max), k = 0, 1, 2, beside the paper's."""
    lines = ["| Task | k=0 | k=1 | k=2 | paper MILP k=0 | k=1 | k=2 |", "|---|---|---|---|---|---|---|"]
    for t in tasks:
        by_k: dict[int, list[float]] = {0: [], 1: [], 2: []}
        for r in results.get((t, "heron"), []):
            for k, seconds in r.get("solve_times", []):
                if k in by_k:
                    by_k[k].append(seconds)
        cells = [f"{mean(v):.3f} ({max(v):.3f})" if v else "-" for v in by_k.values()]
        lines.append(
            f"| {title(t)} | "
            + " | ".join(cells)
            + " | "
            + " | ".join(PAPER_TABLE2.get(t, ("-",) * 3))
            + " |"
        )
    return "\n".join(lines) + "\n"


def write_csv(results: dict[tuple[str, str], list[dict]], path: Path) -> None:
    buffer = io.StringIO(newline="")
    w = csv.writer(buffer)
    keys = ["n", "SR", "SR_checklist", "TR", "B", "TS", "TI", "churn", "shift"]
    w.writerow(["task", "method", *keys])
    for (task, method), rs in sorted(results.items()):
        s = summarize(rs)
        w.writerow([task, method, *(s[k] for k in keys)])
    write_atomic(path, buffer.getvalue())


def plots(
    results: dict[tuple[str, str], list[dict]], tasks: list[str], methods: list[str], out: Path
) -> list[Path]:
    """Bar charts of SR and TI per method and task; the Gantt of one HERON trial per task."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from heron.problem import Entry, Schedule
    from heron.viz import gantt

    written = []
    fig, axes = plt.subplots(1, 2, figsize=(14, 4.5))
    width = 0.8 / max(1, len(methods))
    x = np.arange(len(tasks))
    any_ti = False
    for i, m in enumerate(methods):
        sr = [summarize(results.get((t, m), []))["SR"] or 0.0 for t in tasks]
        ti = [summarize(results.get((t, m), []))["TI"] or 0.0 for t in tasks]
        any_ti = any_ti or any(v > 0 for v in ti)
        axes[0].bar(x + i * width, sr, width, label=m)
        axes[1].bar(x + i * width, ti, width, label=m)
    ti_title = "TI (s, successful trials)" if any_ti else "TI: no successful trial"
    for ax, name in zip(axes, ("SR", ti_title), strict=True):
        ax.set_xticks(x + 0.4 - width / 2, tasks)
        ax.set_title(name)
    if any_ti:  # a log axis of only zeros is matplotlib's "no positive values" UserWarning
        axes[1].set_yscale("log")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path = out / "sr_ti.png"
    with atomic_target(path) as tmp:
        fig.savefig(tmp, dpi=120, format="png")
    plt.close(fig)
    written.append(path)
    for t in tasks:
        trial = next((r for r in results.get((t, "heron"), []) if r["success"]), None)
        if trial is None:
            continue
        entries = tuple(
            Entry(task=e["task"], agent=e["agent"], start=e["start"], end=e["end"]) for e in trial["executed"]
        )
        sched = Schedule(
            status="FEASIBLE", makespan=trial["final_makespan"], solver="executed", entries=entries
        )
        marks = [(r["time"], r["trigger"]) for r in trial["replans"]]
        written.append(
            gantt(
                sched,
                out / f"gantt_{t}.png",
                kinds=trial["kinds"],
                marks=marks,
                title=f"HERON, {title(t)}: executed, makespan {trial['final_makespan']:.1f} s",
            )
        )
    return written
