"""Scheduling benchmark: every solver on the paper's graphs and on random DAGs.

Run: `.venv/bin/python benchmarks/bench_schedulers.py` (or `make bench`). Prints one
table measured in this run: median solve time, makespan, lower bound, gap, status,
and CP-SAT's time as a share of the paper's MILP (HiGHS) on the same instance; then
the travel-aware vs travel-blind comparison on the salad in FloorPlan1.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from rich.console import Console
from rich.table import Table

from heron.problem import AgentTravel, Problem, check_schedule
from heron.schedule import get_scheduler
from heron.schedule.common import lower_bound, retime
from heron.schedule.cpsat import CpSatScheduler
from instances import paper_problems, random_problem

MILP_MAX_TASKS = 50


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
    times, schedule = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        schedule = SOLVERS[solver]().solve(problem, time_limit=time_limit)
        times.append(time.perf_counter() - t0)
    assert schedule is not None
    if schedule.has_solution:
        check_schedule(problem, schedule)
    return {"seconds": statistics.median(times), "schedule": schedule}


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="paper graphs and sizes up to 50 only")
    parser.add_argument("--repeats", type=int, default=11, help="runs per small instance (median)")
    args = parser.parse_args()
    console = Console(width=160)
    instances: list[tuple[str, Problem, float, int]] = []
    for name, p in paper_problems().items():
        instances.append((f"paper {name}", p, 10.0, args.repeats))
    sizes = [10, 20, 50] if args.quick else [10, 20, 50, 100, 200, 500]
    for n in sizes:
        for humans, robots in ((1, 1), (2, 3)):
            limit = 10.0 if n >= 500 else 2.0 if n >= 100 else 10.0
            reps = args.repeats if n <= 20 else 1
            instances.append(
                (f"random n={n} {humans}H{robots}R", random_problem(n, humans, robots, seed=n), limit, reps)
            )
    table = Table(title="Schedulers on one machine, one run (times are medians)")
    for col in (
        "instance",
        "tasks",
        "agents",
        "solver",
        "time (ms)",
        "makespan",
        "lower bound",
        "gap %",
        "status",
        "cpsat/milp time",
    ):
        table.add_column(col, justify="right" if col not in ("instance", "solver", "status") else "left")
    for label, problem, limit, reps in instances:
        lb = lower_bound(problem)
        results = {}
        for solver in SOLVERS:
            if solver in ("milp", "cpsat-makespan") and len(problem.tasks) > MILP_MAX_TASKS:
                continue
            results[solver] = run(solver, problem, limit, reps)
        best_bound = max(
            [
                lb,
                *(
                    x["schedule"].lower_bound or 0.0
                    for x in results.values()
                    if x["schedule"].solver == "cpsat"
                ),
            ]
        )
        for solver, r in results.items():
            s = r["schedule"]
            gap = max(0.0, 100 * (s.makespan - best_bound) / s.makespan) if s.makespan else 0.0
            ratio = ""
            if solver.startswith("cpsat") and "milp" in results:
                ratio = f"{r['seconds'] / results['milp']['seconds']:.3f}"
            table.add_row(
                label,
                str(len(problem.tasks)),
                str(len(problem.agents)),
                solver,
                f"{1000 * r['seconds']:.1f}",
                f"{s.makespan:.2f}" if s.makespan else "-",
                f"{best_bound:.2f}",
                f"{gap:.1f}",
                s.status,
                ratio,
            )
        table.add_section()
    console.print(table)
    console.print(
        f"MILP runs only up to {MILP_MAX_TASKS} tasks (its pair variables grow with n²). "
        "Lower bound: the best of critical path, load, LP relaxation and any proven optimum."
    )
    travel_comparison(console)


if __name__ == "__main__":
    main()
