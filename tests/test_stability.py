"""Plan stability: churn measured per person, and a re-plan objective that keeps plans in place."""

from __future__ import annotations

import pytest

from heron.problem import Entry, PlannedTask, Problem, Schedule, Stability, check_schedule
from heron.schedule import solve
from heron.schedule.stability import plan_churn


def sched(*entries: tuple[str, str, float, float]) -> Schedule:
    es = tuple(Entry(task=t, agent=a, start=s, end=e) for t, a, s, e in entries)
    return Schedule(status="FEASIBLE", makespan=max(e.end for e in es), solver="test", entries=es)


def test_churn_counts_moves_flips_and_the_next_start_by_hand():
    old = sched(("A", "h", 0, 10), ("B", "h", 10, 20), ("C", "h", 20, 30), ("D", "r", 0, 10))
    new = sched(("B", "h", 2, 12), ("A", "h", 12, 22), ("C", "r", 10, 20), ("D", "r", 0, 10))
    [c] = plan_churn(old, new, ["h"], started=set())
    assert (c.moved, c.reordered, c.next_changed) == (1, 1, True)  # C left h; A/B flipped; B is next
    assert c.next_shift == pytest.approx(2.0)  # next task A at 0 before, B at 2 now
    [same] = plan_churn(old, old, ["h"], started=set())
    assert (same.moved, same.reordered, same.next_changed, same.next_shift) == (0, 0, False, 0.0)
    # a started task is no longer the plan's business; a declined one moving off is asked for
    [c2] = plan_churn(old, new, ["h"], started={"A"}, declined={"h": {"C"}})
    assert (c2.moved, c2.reordered, c2.next_changed) == (0, 0, False)


def problem(previous: list[tuple[str, str, float]], **tolerance) -> Problem:
    """Three 10 s tasks a person h or a robot r can do; the best makespan is 20 s."""
    return Problem(
        agents=({"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}),
        tasks=tuple({"id": t, "duration": {"h": 10.0, "r": 10.0}} for t in "ABC"),
        stability=Stability(
            previous=tuple(PlannedTask(task=t, agent=a, start=s) for t, a, s in previous),
            people=("h",),
            **tolerance,
        ),
    )


@pytest.mark.parametrize(
    "previous",
    [
        [("A", "h", 0), ("B", "h", 10), ("C", "r", 0)],
        [("C", "h", 0), ("A", "h", 10), ("B", "r", 0)],
        [("B", "r", 0), ("C", "r", 10), ("A", "h", 0)],
    ],
)
def test_an_equally_short_previous_plan_is_kept_for_the_person(previous):
    p = problem(previous)
    s = solve(p, time_limit=5.0)
    assert s.status == "OPTIMAL" and s.makespan == pytest.approx(20.0)
    assert {(e.task, e.agent) for e in s.entries} == {(t, a) for t, a, _ in previous}
    # the person's tasks keep their starts (the robot's order is free: it is not a person)
    assert {(e.task, e.start) for e in s.entries if e.agent == "h"} == {
        (t, st) for t, a, st in previous if a == "h"
    }


def test_the_tolerance_decides_how_much_makespan_stability_may_cost():
    all_on_h = [("A", "h", 0), ("B", "h", 10), ("C", "h", 20)]
    tight = solve(problem(all_on_h), time_limit=5.0)  # cap 20 + min(2 % of 20, 3 s) = 20.4 s
    assert tight.makespan == pytest.approx(20.0)
    [c] = plan_churn(sched(*[(t, a, s, s + 10) for t, a, s in all_on_h]), tight, ["h"], set())
    assert c.moved == 1 and c.reordered == 0 and not c.next_changed  # one task leaves, A stays first
    loose = problem(all_on_h, tolerance=1.0, tolerance_seconds=15.0)  # cap 20 + min(20, 15) = 35 s
    kept = check_schedule(loose, solve(loose, time_limit=5.0))
    assert {(e.task, e.agent, e.start) for e in kept.entries} == set(all_on_h)
    assert kept.status == "FEASIBLE" and kept.makespan == pytest.approx(30.0)  # not the optimum: no claim
    assert kept.lower_bound == pytest.approx(20.0)


def test_console_replans_with_nothing_new_keep_every_task_on_its_agent(fp1):
    """The console's Session (its config), salad in FloorPlan1: two re-plans one and two
    seconds in, nothing started, nothing learnt. Without the stability objective the puts
    of the lettuce and the tomato went from the robot to the person and back."""
    from heron.agents import default_team
    from heron.api import decompose
    from heron.server.live import LIVE_CONFIG
    from heron.session import Session

    s = Session(scene=fp1, team=default_team(), graph=decompose("make a salad", fp1), config=LIVE_CONFIG)
    first = {e.task: e.agent for e in s.schedule.entries}
    for t in (1.0, 2.0):
        s.step_replan(t)  # a re-plan, nothing else
        assert {e.task: e.agent for e in s.schedule.entries} == first
    assert [c.moved for r in s.replans[1:] for c in r.churn] == [0, 0]
