"""Travel-aware scheduling and re-planning from a live state, on the physics salad."""

import itertools

import numpy as np
import pytest

from heron.api import estimate, load_graph
from heron.problem import AgentTravel, Problem, RunningTask, schedule_violations
from heron.schedule import get_scheduler, solve
from heron.schedule.common import retime
from tests.conftest import EXAMPLES


@pytest.fixture(scope="module")
def salad() -> Problem:
    return estimate(load_graph(EXAMPLES / "salad_graph.json"), "FloorPlan1").problem


def test_travel_aware_is_never_longer_than_travel_blind(salad):
    aware = solve(salad, "cpsat", time_limit=10)
    blind = solve(salad.replace(travel={a: AgentTravel() for a in salad.travel}), "cpsat", time_limit=10)
    evaluated = retime(salad, list(blind.entries))
    assert (
        schedule_violations(
            salad, blind.replace(entries=tuple(evaluated), makespan=max(e.end for e in evaluated))
        )
        == []
    )
    assert aware.makespan <= max(e.end for e in evaluated) + 1e-6
    # Travel is really counted: the first task of each agent waits for its drive from the start.
    for seq in aware.by_agent().values():
        assert seq[0].travel > 0 and seq[0].start >= seq[0].travel - 1e-6


def test_replan_mid_run_keeps_done_and_running_in_place(salad):
    first = solve(salad, "cpsat", time_limit=10)
    now = 20.0
    done = [e.task for e in first.entries if e.end <= now]
    running = [e for e in first.entries if e.start < now < e.end]
    assert done and running
    run = running[0]
    later = salad.replace(
        now=now,
        done=done,
        running=[RunningTask(task=run.task, agent=run.agent, remaining=run.end - now)],
        available_from={"human": now + 10.0} if run.agent != "human" else {},
    )
    for solver in ("cpsat", "milp", "greedy", "fifo"):
        s = solve(later, solver, time_limit=10, hint=first)  # solve() validates the schedule
        ids = {e.task for e in s.entries}
        assert ids.isdisjoint(done)
        kept = s.entry(run.task)
        assert (kept.agent, kept.start, kept.end) == (run.agent, now, pytest.approx(run.end, abs=2e-3))
        assert all(e.start >= now - 1e-6 for e in s.entries)
        if run.agent != "human":
            assert all(e.start - e.travel >= now + 10.0 - 2e-3 for e in s.entries if e.agent == "human")


def test_warm_start_reaches_the_same_optimum(salad):
    cold = solve(salad, "cpsat", time_limit=10)
    warm = solve(salad, "cpsat", time_limit=10, hint=cold)
    assert warm.status == "OPTIMAL" and warm.makespan == pytest.approx(cold.makespan)


def test_secondary_objectives_keep_the_optimal_makespan():
    p = Problem.model_validate(
        {
            "agents": [{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}],
            "tasks": [
                {"id": "a", "duration": {"human": 4, "robot": 4}},
                {"id": "b", "duration": {"human": 4, "robot": 4}},
                {"id": "c", "duration": {"human": 10}},
            ],
        }
    )
    s = solve(p, "cpsat")
    assert s.makespan == pytest.approx(10.0)
    # Any split reaches 10 s; balance prefers giving both a and b to the robot (8 vs 10).
    assert {e.task for e in s.entries if e.agent == "robot"} == {"a", "b"}


def _brute_force(problem: Problem) -> float:
    """Optimal makespan by enumerating assignments and per-agent orders (tiny instances only)."""
    ids = [t.id for t in problem.tasks]
    preds = {t: {a for a, b in problem.deps if b == t} for t in ids}
    best = float("inf")
    agents = problem.agent_ids()
    for assign in itertools.product(agents, repeat=len(ids)):
        if any(a not in problem.task(t).duration for t, a in zip(ids, assign, strict=True)):
            continue
        for order in itertools.permutations(ids):  # one global order induces every per-agent order
            pos = {t: i for i, t in enumerate(order)}
            if any(pos[a] > pos[b] for a, b in problem.deps):
                continue
            free = dict.fromkeys(agents, 0.0)
            end: dict[str, float] = {}
            for t in order:
                a = assign[ids.index(t)]
                start = max([free[a], *(end[p] for p in preds[t])])
                end[t] = start + problem.task(t).duration[a]
                free[a] = end[t]
            best = min(best, max(end.values()))
    return best


@pytest.mark.parametrize("seed", range(6))
def test_exact_solvers_match_exhaustive_search(seed):
    rng = np.random.default_rng(seed)
    n = 5
    tasks = []
    for i in range(n):
        d = float(rng.integers(1, 9))
        duration = {"human": d}
        if rng.random() > 0.3:
            duration["robot"] = float(rng.integers(1, 12))
        tasks.append({"id": f"t{i}", "duration": duration})
    deps = [[f"t{i}", f"t{j}"] for i in range(n) for j in range(i + 1, n) if rng.random() < 0.3]
    p = Problem.model_validate(
        {
            "agents": [{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}],
            "tasks": tasks,
            "deps": deps,
        }
    )
    optimum = _brute_force(p)
    for solver in ("cpsat", "milp"):
        s = get_scheduler(solver).solve(p, time_limit=10)
        assert s.status == "OPTIMAL" and s.makespan == pytest.approx(optimum, abs=1e-3), solver
    for solver in ("greedy", "fifo"):
        assert get_scheduler(solver).solve(p).makespan >= optimum - 1e-3


def test_large_instance_returns_a_valid_schedule_within_a_short_limit():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    from instances import random_problem

    p = random_problem(200, 2, 3, seed=7)
    s = solve(p, "cpsat", time_limit=1.0)
    assert s.has_solution  # solve() validated it
    assert s.lower_bound is not None and s.lower_bound <= s.makespan
    assert s.solve_seconds < 5.0  # the limit is honoured (generously, the machine may be busy)
