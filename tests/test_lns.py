"""HERON's large-neighbourhood search (heron.schedule.lns): never invalid, never worse
than its start, never below the optimum, it finds what a hand count gives, and the same
seed gives the same schedule."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings

from heron.problem import Entry, Problem, Schedule, schedule_violations
from heron.schedule import lns
from heron.schedule.common import Clock, lower_bound, span_of
from heron.schedule.greedy import greedy_entries
from heron.schedule.lns import improve, neighbourhood
from tests.exact_reference import exact_makespan
from tests.scenarios import all_on_one_agent, two_and_two
from tests.test_schedule_property import TOL, problems


def as_schedule(problem: Problem, entries: list[Entry]) -> Schedule:
    span = span_of(problem, entries)
    return Schedule(status="FEASIBLE", solver="lns", makespan=span, entries=tuple(entries))


def test_five_tasks_all_on_one_agent_are_split_into_the_optimum_by_hand():
    problem, start = all_on_one_agent()  # 12 s on the human; the optimum 6 s (by hand)
    assert span_of(problem, start) == 12.0
    found = improve(problem, start, 6.0, Clock(10.0), 5.0, seed=0)
    assert schedule_violations(problem, as_schedule(problem, found)) == []
    assert span_of(problem, found) == 6.0
    on_robot = sorted(e.task for e in found if e.agent == "robot")
    assert on_robot in (["a", "b"], ["c", "d", "e"])


def test_identical_robots_share_the_work_by_hand():
    # Three interchangeable robots (same durations, same start), six 2 s tasks all on
    # robot r1 one after another (12 s). The main model breaks the robots' symmetry (r2
    # only after r1, ...); the search's model must not, or fixing tasks on r2 or r3 while
    # r1 keeps others would be infeasible. Optimum: two tasks per robot, 4 s = 12 s / 3.
    robots = ("r1", "r2", "r3")
    problem = Problem.model_validate(
        {
            "agents": [{"id": r, "kind": "robot"} for r in robots],
            "tasks": [{"id": f"t{i}", "duration": dict.fromkeys(robots, 2.0)} for i in range(6)],
        }
    )
    start = [Entry(task=f"t{i}", agent="r1", start=2.0 * i, end=2.0 * i + 2) for i in range(6)]
    found = improve(problem, start, 4.0, Clock(10.0), 5.0, seed=1)
    assert schedule_violations(problem, as_schedule(problem, found)) == []
    assert span_of(problem, found) == 4.0
    assert sorted(sum(e.agent == r for e in found) for r in robots) == [2, 2, 2]


def test_the_same_seed_and_steps_give_the_same_schedule(monkeypatch: pytest.MonkeyPatch):
    # Steps are bounded by CP-SAT's deterministic time (one worker): with the wall cap
    # out of the way, a given seed and number of steps is one schedule however loaded
    # the machine. Twelve tasks on a chain-free 2 + 2 team, started all on one human.
    monkeypatch.setattr(lns, "STEP_WALL", 60.0)
    problem = two_and_two(12, [["t0", "t4"], ["t1", "t5"], ["t4", "t8"], ["t2", "t9"]])
    start = greedy_entries(problem)
    runs = [improve(problem, start, 0.0, Clock(120.0), 60.0, seed=seed, steps=5) for seed in (4, 4, 9)]
    assert runs[0] == runs[1]
    for found in runs:
        assert schedule_violations(problem, as_schedule(problem, found)) == []
        assert span_of(problem, found) <= span_of(problem, start)


def test_a_neighbourhood_is_as_large_as_asked_made_of_movable_tasks_and_seeded():
    entries = [Entry(task=f"t{i}", agent=("h", "r")[i % 2], start=float(i), end=i + 1.0) for i in range(12)]
    movable = [f"t{i}" for i in range(12) if i != 5]
    for step in range(6):  # every kind, twice
        first = neighbourhood(entries, movable, 4, np.random.default_rng(7), step)
        again = neighbourhood(entries, movable, 4, np.random.default_rng(7), step)
        assert first == again
        assert first <= set(movable) and len(first) == 4
    window = neighbourhood(entries, movable, 4, np.random.default_rng(1), 0)
    starts = sorted(int(t[1:]) for t in window)  # consecutive by start among the movable ones
    assert [movable.index(f"t{i}") for i in starts] == list(
        range(movable.index(f"t{starts[0]}"), movable.index(f"t{starts[0]}") + 4)
    )


@settings(max_examples=40, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(problems())
def test_improving_a_greedy_schedule_keeps_it_valid_and_between_the_optimum_and_the_start(problem):
    optimum = exact_makespan(problem)
    if optimum is None or not problem.open_tasks():
        return
    start = greedy_entries(problem)
    found = improve(problem, start, lower_bound(problem, lp=False), Clock(5.0), 0.15, seed=3)
    assert schedule_violations(problem, as_schedule(problem, found)) == []
    assert optimum - TOL <= span_of(problem, found) <= span_of(problem, start) + 1e-9
