"""Every registered scheduler against an independent exact search on generated Problems.

Problems have up to 6 tasks and 2-4 agents (humans and robots), with travel, unary
resources, done and running tasks, `now` > 0, agents available later than now, tasks
that take no time (on every agent, or on some; chains of them start together), tasks
whose last part runs on its own (unattended), and running tasks their agent has left to
run on its own (released; such an agent may have a second running task).
For every scheduler: the schedule is valid (`solve` validates), never shorter than the
optimum, OPTIMAL only at the optimum, the lower bound never above the optimum, and
INFEASIBLE only when no schedule exists. And cpsat's OPTIMAL is the optimum of its whole
objective (makespan, then imbalance + switches), checked against every assignment.
"""

from __future__ import annotations

import itertools
import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from heron.problem import Problem
from heron.schedule import solve, solver_names
from heron.schedule.common import lower_bound
from tests.exact_reference import exact_makespan

LOCATIONS = ("P0", "P1", "P2")
RESOURCES = ("Stove", "Knife")
TOL = 2e-3


@st.composite
def problems(draw: st.DrawFn) -> Problem:
    humans = draw(st.integers(1, 2))
    robots = draw(st.integers(1, 2))
    agents = [{"id": f"h{i}", "kind": "human"} for i in range(humans)]
    agents += [{"id": f"r{i}", "kind": "robot"} for i in range(robots)]
    ids = [a["id"] for a in agents]
    n = draw(st.integers(1, 6))
    tenths = st.integers(5, 300).map(lambda k: k / 10)
    tasks = []
    for i in range(n):
        able = draw(st.lists(st.sampled_from(ids), min_size=1, max_size=len(ids), unique=True))
        instant = draw(st.integers(0, 3)) == 0  # a task that takes no time (a check, a signal)
        seconds = st.just(0.0) if instant else st.one_of(tenths, tenths, tenths, st.just(0.0))
        task: dict = {"id": f"t{i}", "duration": {a: draw(seconds) for a in able}}
        loc = draw(
            st.one_of(st.none(), st.sampled_from(LOCATIONS), st.tuples(*[st.sampled_from(LOCATIONS)] * 2))
        )
        if loc is not None:
            task["location"] = loc
        task["resources"] = draw(st.lists(st.sampled_from(RESOURCES), max_size=2, unique=True))
        if draw(st.integers(0, 3)) == 0:  # its last part runs on its own (a pot boiling)
            shortest = min(task["duration"].values())
            task["unattended"] = math.floor(shortest * draw(st.sampled_from([0.25, 0.5, 1.0])) * 10) / 10
        tasks.append(task)
    deps = [[f"t{i}", f"t{j}"] for j in range(n) for i in range(j) if draw(st.integers(0, 3)) == 0]
    travel = {}
    for a in ids:
        if draw(st.booleans()):
            pairs = [(x, y) for x in LOCATIONS for y in LOCATIONS if x != y]
            travel[a] = {
                "from_start": {loc: draw(st.integers(0, 40)) / 10 for loc in LOCATIONS},
                "between": [[x, y, draw(st.integers(0, 60)) / 10] for x, y in pairs],
            }
    preds = {f"t{j}": {a for a, b in deps if b == f"t{j}"} for j in range(n)}
    done: list[str] = []
    for t in (f"t{i}" for i in range(n)):
        if preds[t] <= set(done) and draw(st.integers(0, 4)) == 0:
            done.append(t)
    now = draw(st.sampled_from([0.0, 0.0, 5.0, 12.5]))
    running, busy, holding = [], set(), set()
    for t in tasks:
        if t["id"] in done or not preds[t["id"]] <= set(done) or draw(st.integers(0, 2)) > 0:
            continue
        # released: its agent left it to run on its own, and may have another running task
        released = draw(st.integers(0, 2)) == 0
        free = [a for a in t["duration"] if released or a not in busy]
        if free:
            agent = draw(st.sampled_from(free))
            (holding if released else busy).add(agent)
            left = draw(st.one_of(tenths, tenths, st.just(0.0)))
            run = {"task": t["id"], "agent": agent, "remaining": left / 2}
            running.append({**run, "released": True} if released else run)
    available_from: dict[str, float | None] = {}
    for a in ids:
        choice = draw(st.integers(0, 5))
        if choice == 1:
            available_from[a] = now + draw(st.integers(1, 400)) / 10  # later than now
        elif choice == 2:
            available_from[a] = max(0.0, now - 3.0)
        elif choice == 3 and a not in busy | holding:
            available_from[a] = None
    return Problem.model_validate(
        {
            "agents": agents,
            "tasks": tasks,
            "deps": deps,
            "travel": travel,
            "available_from": available_from,
            "now": now,
            "done": done,
            "running": running,
        }
    )


def check_against_optimum(problem: Problem, solver: str, optimum: float | None) -> None:
    s = solve(problem, solver, time_limit=2.0)  # raises ScheduleError on an invalid schedule
    if optimum is None:
        assert s.status == "INFEASIBLE", f"{solver}: {s.status} but no schedule exists"
        return
    assert s.has_solution, f"{solver}: {s.status} ({s.reason}) but the optimum is {optimum}"
    assert s.makespan >= optimum - TOL, f"{solver}: {s.makespan} beats the optimum {optimum}"
    if s.status == "OPTIMAL":
        assert s.makespan <= optimum + TOL, f"{solver}: OPTIMAL {s.makespan}, optimum {optimum}"
    assert s.lower_bound is not None and s.lower_bound <= optimum + TOL, (
        f"{solver}: lower bound {s.lower_bound} above the optimum {optimum}"
    )


@settings(max_examples=320, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(problems())
def test_every_scheduler_against_the_exact_search(problem):
    optimum = exact_makespan(problem)
    if optimum is not None:
        assert lower_bound(problem) <= optimum + TOL
    for solver in solver_names():
        check_against_optimum(problem, solver, optimum)


@pytest.mark.parametrize(
    ("data", "optimum"),
    [
        # Travel 3 s from the start; A 2 s then B 4 s with a 5 s move between: 3+2+5+4 = 14.
        (
            {
                "agents": [{"id": "r", "kind": "robot"}],
                "tasks": [
                    {"id": "A", "duration": {"r": 2}, "location": "P0"},
                    {"id": "B", "duration": {"r": 4}, "location": "P1"},
                ],
                "deps": [["A", "B"]],
                "travel": {"r": {"from_start": {"P0": 3}, "between": [["P0", "P1", 5]]}},
            },
            14.0,
        ),
        # The human runs A until 40, is back at 50, then moves 5 s to B (2 s): 57.
        (
            {
                "agents": [{"id": "h", "kind": "human"}],
                "tasks": [
                    {"id": "A", "duration": {"h": 45}, "location": "P0"},
                    {"id": "B", "duration": {"h": 2}, "location": "P1"},
                ],
                "travel": {"h": {"between": [["P0", "P1", 5]]}},
                "running": [{"task": "A", "agent": "h", "remaining": 40}],
                "available_from": {"h": 50},
            },
            57.0,
        ),
    ],
)
def test_the_exact_search_by_hand(data, optimum):
    problem = Problem.model_validate(data)
    assert exact_makespan(problem) == pytest.approx(optimum)
    for solver in solver_names():
        check_against_optimum(problem, solver, optimum)


@st.composite
def balance_problems(draw: st.DrawFn) -> Problem:
    """Small problems where the secondary terms decide: few distinct durations (so ties in
    the makespan and options of one size are common), one-agent tasks, a shared resource
    and an agent available later."""
    agents = [{"id": "h0", "kind": "human"}, {"id": "r0", "kind": "robot"}]
    third = draw(st.sampled_from([None, "human", "robot"]))
    if third is not None:
        agents.append({"id": f"{third[0]}1", "kind": third})
    ids = [a["id"] for a in agents]
    seconds = st.sampled_from([2.0, 3.0, 4.5, 6.0])
    tasks = []
    for i in range(draw(st.integers(2, 5))):
        able = draw(st.lists(st.sampled_from(ids), min_size=1, max_size=len(ids), unique=True))
        size = draw(seconds)
        durations = {a: size if draw(st.integers(0, 2)) else draw(seconds) for a in able}
        task: dict = {"id": f"t{i}", "duration": durations}
        if draw(st.integers(0, 3)) == 0:
            task["resources"] = ["Stove"]
        tasks.append(task)
    n = len(tasks)
    deps = [[f"t{i}", f"t{j}"] for j in range(n) for i in range(j) if draw(st.integers(0, 2)) == 0]
    late = {draw(st.sampled_from(ids)): draw(st.sampled_from([0.0, 1.5, 3.0]))}
    return Problem.model_validate({"agents": agents, "tasks": tasks, "deps": deps, "available_from": late})


def lexicographic_optimum(problem: Problem) -> tuple[float, int]:
    """(makespan, imbalance + switches) of the best assignment, each assignment's makespan
    by the exact search: cpsat's objective with its default weights (1 and 1), the
    imbalance between human and robot busy time in whole seconds."""
    kinds = {a.id: a.kind for a in problem.agents}
    options = [[(t.id, a, d) for a, d in t.duration.items()] for t in problem.tasks]
    best: tuple[float, int] | None = None
    for choice in itertools.product(*options):
        pinned = zip(problem.tasks, choice, strict=True)
        only = problem.replace(tasks=[t.replace(duration={a: d}) for t, (_, a, d) in pinned])
        span = exact_makespan(only)
        if span is None:
            continue
        busy = {"human": 0, "robot": 0}
        for _, a, d in choice:
            busy[kinds[a]] += round(d)
        agent = {t: a for t, a, _ in choice}
        switches = sum(agent[a] != agent[b] for a, b in problem.deps)
        key = (round(span, 3), abs(busy["human"] - busy["robot"]) + switches)
        best = key if best is None else min(best, key)
    assert best is not None
    return best


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(balance_problems())
def test_cpsat_is_lexicographically_optimal(problem):
    """OPTIMAL from cpsat is the optimum of its whole objective: the makespan, then
    imbalance + switches among the schedules of that makespan (checked against every
    assignment, each timed by the exact search)."""
    s = solve(problem, "cpsat", time_limit=10.0)  # <= 5 tasks: proven in milliseconds
    span, secondary = lexicographic_optimum(problem)
    assert s.status == "OPTIMAL", f"cpsat: {s.status} ({s.reason}) on {len(problem.tasks)} tasks in 10 s"
    assert s.makespan == pytest.approx(span, abs=TOL)
    kinds = {a.id: a.kind for a in problem.agents}
    busy = {"human": 0, "robot": 0}
    for e in s.entries:
        busy[kinds[e.agent]] += round(problem.task(e.task).duration[e.agent])
    agent = {e.task: e.agent for e in s.entries}
    switches = sum(agent[a] != agent[b] for a, b in problem.deps)
    assert abs(busy["human"] - busy["robot"]) + switches == secondary
