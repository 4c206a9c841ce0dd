"""The assignment search that seeds CP-SAT on large problems."""

import sys
from pathlib import Path

import pytest

from heron.problem import Problem, Schedule, schedule_violations
from heron.schedule import solve
from heron.schedule.common import assignment_lp, lower_bound
from heron.schedule.cpsat import CpSatScheduler
from heron.schedule.greedy import best_greedy, randomized_greedy
from heron.schedule.search import dispatch, search_assignment
from tests.scenarios import HR

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from instances import random_problem


def as_schedule(entries) -> Schedule:
    return Schedule(
        status="FEASIBLE", solver="search", makespan=max(e.end for e in entries), entries=tuple(entries)
    )


def test_dispatch_by_hand():
    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [
                {"id": "a", "duration": {"human": 3, "robot": 5}},
                {"id": "b", "duration": {"human": 2, "robot": 4}},
                {"id": "c", "duration": {"human": 4}},
                {"id": "boil", "duration": {"human": 6, "robot": 6}, "resources": ["StoveBurner"]},
                {"id": "heat", "duration": {"human": 1, "robot": 1}, "resources": ["StoveBurner"]},
            ],
            "deps": [["a", "c"]],
        }
    )
    assignment = {"a": "robot", "b": "human", "c": "human", "boil": "robot", "heat": "human"}
    got = {e.task: (e.agent, e.start, e.end) for e in dispatch(p, assignment)}
    # Chains after each task (own time included): a 9 (a then c), boil 6, c 4, b 2, heat 1.
    # t=0: the robot takes a (9 > 6), the human b (2 > 1). t=2: the human heats (burner
    # 2-3). t=5: a ends, c is released; the robot boils (burner free since 3), the human
    # does c 5-9. The boil ends at 11.
    assert got == {
        "a": ("robot", 0.0, 5.0),
        "b": ("human", 0.0, 2.0),
        "heat": ("human", 2.0, 3.0),
        "boil": ("robot", 5.0, 11.0),
        "c": ("human", 5.0, 9.0),
    }
    # Both burner tasks on different agents at once would overlap: dispatch serialises them.
    both = dispatch(p, {"a": "human", "b": "human", "c": "human", "boil": "robot", "heat": "human"})
    assert schedule_violations(p, as_schedule(both)) == []


def test_dispatch_keeps_running_tasks_and_waits_for_availability():
    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [
                {"id": "r", "duration": {"human": 5, "robot": 5}},
                {"id": "s", "duration": {"human": 2, "robot": 3}},
                {"id": "t", "duration": {"human": 2, "robot": 3}},
            ],
            "deps": [["r", "s"]],
            "now": 10,
            "running": [{"task": "r", "agent": "robot", "remaining": 4}],
            "available_from": {"human": 20},
        }
    )
    entries = dispatch(p, {"r": "robot", "s": "human", "t": "robot"})
    got = {e.task: (e.agent, e.start, e.end) for e in entries}
    assert got == {"r": ("robot", 10.0, 14.0), "t": ("robot", 14.0, 17.0), "s": ("human", 20.0, 22.0)}
    assert schedule_violations(p, as_schedule(entries)) == []


def test_search_is_reproducible_valid_and_no_worse_than_its_lp_start():
    p = random_problem(60, 2, 3, seed=3)
    first = search_assignment(p, seconds=None, moves=80, seed=5)
    again = search_assignment(p, seconds=None, moves=80, seed=5)
    assert first == again
    assert schedule_violations(p, as_schedule(first)) == []
    _, x = assignment_lp(p)
    rounded = {t.id: max(t.duration, key=lambda a, t=t: x.get((t.id, a), 0.0)) for t in p.tasks}
    plain = max(e.end for e in dispatch(p, rounded))
    assert max(e.end for e in first) <= plain + 1e-9


def test_200_tasks_5_agents_within_5_percent_of_the_bound():
    """The issue's target, with a deterministic budget (the same moves on any machine)."""
    p = random_problem(200, 2, 3, seed=200)
    s = CpSatScheduler(deterministic=True).solve(p, time_limit=0.5)
    assert schedule_violations(p, s) == []
    bound = lower_bound(p)
    assert (s.makespan - bound) / s.makespan <= 0.05


@pytest.mark.parametrize("seed", [1, 2])
def test_large_problems_beat_the_list_schedule(seed):
    p = random_problem(120, 2, 3, seed=seed)
    searched = CpSatScheduler(deterministic=True).solve(p, time_limit=0.5)  # the same on any machine
    assert searched.makespan < solve(p, "greedy").makespan


def test_randomized_list_schedules_are_reproducible_valid_and_beat_the_guided_ones_at_10_agents():
    p = random_problem(100, 4, 6, seed=110)  # the benchmark's 100 x 10 instance
    _, x = assignment_lp(p)
    first = randomized_greedy(p, x, seed=3, runs=40)
    assert first == randomized_greedy(p, x, seed=3, runs=40)
    assert schedule_violations(p, as_schedule(first)) == []
    assert max(e.end for e in first) < max(e.end for e in best_greedy(p, x))
    # the scheduler keeps the shorter of them (deterministic budget: the same on any machine)
    s = CpSatScheduler(deterministic=True).solve(p, time_limit=0.5)
    assert schedule_violations(p, s) == []
    assert s.makespan <= max(e.end for e in best_greedy(p, x)) + 1e-9
