"""Scheduling benchmark: every solver on the paper's graphs and on random DAGs.

Run: `.venv/bin/python benchmarks/bench_schedulers.py` (or `make bench`; needs the
`bench` extra for PyJobShop). Prints, measured in this run: the paper's graphs (median
wall and CPU time, makespan, bound, status, the MILP's time over each solver's, wall and
CPU: the CPU time depends far less on how loaded the machine is); random DAGs up to
2,000 tasks and 10 agents with HERON, greedy and PyJobShop on the same limits (wall time
of the whole `solve()` call beside the limit, gap to the own bound, distance to the
best known); then the travel-aware vs travel-blind comparison on the salad.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("HERON_MAX_TASKS", "5000")  # the 2,000-task instance is above the default limit

from rich.console import Console
from rich.table import Table

from heron.problem import AgentTravel, Problem, check_schedule
from heron.schedule import get_scheduler, solve
from heron.schedule.common import LP_LOADER, retime
from heron.schedule.cpsat import CpSatScheduler
from instances import paper_problems, random_problem
from pyjobshop_adapter import solve_pyjobshop

BEST_KNOWN = Path(__file__).resolve().parent / "data" / "best_known.json"


#: Solvers of the table. `cpsat-makespan` is CP-SAT with the MILP's objective (makespan
#: only, no balance or switch terms): the like-for-like speed comparison.
SOLVERS = {
    "cpsat": lambda: get_scheduler("cpsat"),
    "cpsat-makespan": lambda: CpSatScheduler(balance_weight=0, switch_weight=0),
    "milp": lambda: get_scheduler("milp"),
    "greedy": lambda: get_scheduler("greedy"),
    "fifo": lambda: get_scheduler("fifo"),
}


def run(solver: str, problem: Problem, time_limit: float, repeats: int) -> dict:
    """Median wall and CPU seconds (every thread of this process) of `repeats` calls."""
    times, cpu, schedule = [], [], None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        schedule = SOLVERS[solver]().solve(problem, time_limit=time_limit)
        times.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    assert schedule is not None
    if schedule.has_solution:
        check_schedule(problem, schedule)
    return {"seconds": statistics.median(times), "cpu": statistics.median(cpu), "schedule": schedule}


def travel_comparison(console: Console) -> None:
    """Salad on FloorPlan1 with physics travel: CP-SAT with travel vs CP-SAT blind to it."""
    from heron.api import estimate, load_graph

    root = Path(__file__).resolve().parents[1]
    problem = estimate(load_graph(root / "examples" / "salad_graph.json"), "FloorPlan1").problem
    aware = get_scheduler("cpsat").solve(problem, time_limit=10)
    blind_problem = problem.replace(travel={a: AgentTravel() for a in problem.travel})
    blind = get_scheduler("cpsat").solve(blind_problem, time_limit=10)
    blind_entries = retime(problem, list(blind.entries))
    blind_span = max(e.end for e in blind_entries)
    table = Table(title="Travel-aware vs travel-blind CP-SAT, salad on FloorPlan1 (physics estimates)")
    for col in ("schedule", "makespan with real travel (s)", "status"):
        table.add_column(col)
    table.add_row("travel-aware (circuit per agent)", f"{aware.makespan:.2f}", aware.status)
    table.add_row("travel-blind, then re-timed with travel", f"{blind_span:.2f}", blind.status)
    table.add_row(
        "shorter by",
        f"{blind_span - aware.makespan:.2f} s ({100 * (blind_span - aware.makespan) / blind_span:.1f} %)",
        "",
    )
    console.print(table)


def paper_table(console: Console, repeats: int) -> None:
    """The paper's graphs: every solver, median of `repeats` runs, CP-SAT vs the MILP."""
    table = Table(title=f"The paper's graphs (1 human + 1 robot), median of {repeats} runs, limit 10 s")
    cols = ("graph", "tasks", "solver", "time (ms)", "CPU (ms)", "makespan", "bound", "status")
    for col in (*cols, "milp / this", "CPU: milp / this"):
        table.add_column(col, justify="left" if col in ("graph", "solver", "status") else "right")
    for name, problem in paper_problems().items():
        results = {s: run(s, problem, 10.0, repeats) for s in SOLVERS}
        pjs = [solve_pyjobshop(problem, 10.0) for _ in range(max(1, repeats // 2))]
        milp, milp_cpu = results["milp"]["seconds"], results["milp"]["cpu"]
        for solver, r in results.items():
            s = r["schedule"]
            ratios = (
                (f"{milp / r['seconds']:.0f}x", f"{milp_cpu / r['cpu']:.0f}x")
                if solver.startswith("cpsat")
                else ("", "")
            )
            table.add_row(
                name,
                str(len(problem.tasks)),
                solver,
                f"{1000 * r['seconds']:.1f}",
                f"{1000 * r['cpu']:.1f}",
                f"{s.makespan:.2f}",
                f"{s.lower_bound:.2f}",
                s.status,
                *ratios,
            )
        secs = statistics.median(p.seconds for p in pjs)
        table.add_row(
            name,
            str(len(problem.tasks)),
            "pyjobshop",
            f"{1000 * secs:.1f}",
            "",
            f"{pjs[0].makespan:.2f}",
            f"{pjs[0].lower_bound:.2f}",
            pjs[0].status,
            f"{milp / secs:.0f}x",
            "",
        )
        table.add_section()
    console.print(table)


def random_instances(quick: bool) -> list[tuple[str, Problem, float]]:
    """(label, problem, time limit): sizes x teams of the issue, 10 agents = 4 humans + 6 robots."""
    sizes = [(20, 2, 3, 2.0), (50, 2, 3, 2.0), (50, 4, 6, 1.0), (100, 4, 6, 2.0)]
    if not quick:
        sizes += [(200, 2, 3, 2.0), (200, 4, 6, 2.0), (500, 2, 3, 2.0), (1000, 2, 3, 2.0), (2000, 2, 3, 2.0)]
    return [(f"n={n} {h}H{r}R", random_problem(n, h, r, seed=n + h + r), limit) for n, h, r, limit in sizes]


def random_table(console: Console, quick: bool, best_known: dict[str, float]) -> None:
    """HERON (CP-SAT), greedy and PyJobShop on random DAGs, one run each; solve() wall time."""
    table = Table(title="Random layered DAGs, one run each (wall = the whole solve() call)")
    cols = ("instance", "solver", "limit (s)", "wall (s)", "makespan", "own bound", "gap %", "status")
    for col in (*cols, "vs best known"):
        table.add_column(col, justify="left" if col in ("instance", "solver", "status") else "right")
    for label, problem, limit in random_instances(quick):
        rows = []
        for solver in ("cpsat", "greedy"):
            t0 = time.perf_counter()
            s = solve(problem, solver, time_limit=limit)
            rows.append((solver, time.perf_counter() - t0, s.makespan, s.lower_bound, s.status))
        pjs = solve_pyjobshop(problem, limit)
        rows.append(("pyjobshop", pjs.seconds, pjs.makespan, pjs.lower_bound, pjs.status))
        best = best_known.get(label)
        for solver, wall, span, bound, status in rows:
            gap = f"{100 * (span - bound) / span:.1f}" if span else "-"
            versus = f"{100 * (span / best - 1):+.1f} %" if span and best else ""
            table.add_row(
                label, solver, f"{limit:g}", f"{wall:.2f}", f"{span:.2f}" if span else "-",
                f"{bound:.2f}", gap, status, versus,
            )  # fmt: skip
        table.add_section()
    console.print(table)


def compute_best_known(seconds: float = 60.0) -> dict[str, float]:
    """Best makespan of HERON and PyJobShop at `seconds` each, on the 100 x 10 instance."""
    out = {}
    for label, problem, _ in random_instances(quick=True):
        if label != "n=100 4H6R":
            continue
        heron = solve(problem, "cpsat", time_limit=seconds).makespan
        pjs = solve_pyjobshop(problem, seconds).makespan
        out[label] = min(x for x in (heron, pjs) if x is not None)
        print(f"{label}: HERON {heron:.2f}, PyJobShop {pjs}, best {out[label]:.2f} ({seconds:g} s each)")
    BEST_KNOWN.write_text(json.dumps(out, indent=2) + "\n")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="paper graphs and sizes up to 100 only")
    parser.add_argument("--repeats", type=int, default=11, help="runs per paper graph (median)")
    parser.add_argument(
        "--best-known", action="store_true", help="recompute the best known 100 x 10 makespan (2 x 60 s)"
    )
    parser.add_argument("--only", choices=("paper", "random", "travel"), help="print only this table")
    args = parser.parse_args()
    console = Console(width=160)
    for solver in SOLVERS:  # load every solver once: start-up is bench_startup.py's business
        run(solver, random_problem(8, 1, 1, seed=1), 1.0, 1)
    LP_LOADER.get(None)  # and scipy's LP, which a cold process imports in the background
    best_known = compute_best_known() if args.best_known else json.loads(BEST_KNOWN.read_text())
    if args.only in (None, "paper"):
        paper_table(console, args.repeats)
    if args.only in (None, "random"):
        random_table(console, args.quick, best_known)
    console.print(
        "gap: (makespan - own lower bound) / makespan. Best known: the best of HERON and PyJobShop "
        f"at 60 s each ({BEST_KNOWN.name}). Load average now: {os.getloadavg()[0]:.1f} on "
        f"{os.cpu_count()} cores (shared with other jobs: times are upper bounds)."
    )
    if args.only in (None, "travel"):
        travel_comparison(console)


if __name__ == "__main__":
    main()
