"""The critical-path tabu search (heron.schedule.tabu): valid schedules, never worse than
its start, never below the optimum, the optimum of hand-worked cases, the same schedule
for the same seed, and it declines the problems its longest path cannot time."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from heron.problem import Entry, Problem, Schedule, schedule_violations
from heron.schedule import tabu
from heron.schedule.common import infeasibility_reason, lower_bound, span_of
from heron.schedule.greedy import greedy_entries
from tests.exact_reference import exact_makespan
from tests.scenarios import INSTANT_CHAIN, SCENARIOS, all_on_one_agent, two_and_two
from tests.test_schedule_property import TOL, problems


def as_schedule(problem: Problem, entries: list[Entry]) -> Schedule:
    span = span_of(problem, entries)
    return Schedule(status="FEASIBLE", solver="tabu", makespan=span, entries=tuple(entries))


def searched(problem: Problem, start: list[Entry], seed: int = 0, iterations: int = 200) -> list[Entry]:
    found = tabu.improve(problem, start, lower_bound(problem, lp=False), None, None, seed, iterations)
    assert schedule_violations(problem, as_schedule(problem, found)) == []
    assert span_of(problem, found) <= span_of(problem, start) + 1e-9
    return found


@st.composite
def timed_problems(draw: st.DrawFn, unattended: bool = False) -> Problem:
    """The property test's Problems without travel and resources (what `applies` takes);
    with `unattended`, a part of each task runs on its own and some running tasks are
    left to run by their agents."""
    data = draw(problems()).model_dump()
    data["travel"] = {}
    for task in data["tasks"]:
        task["resources"], task["location"] = (), None
        if unattended:
            task["unattended"] = round(min(task["duration"].values()) * draw(st.sampled_from([0, 0.5, 1])), 2)
    if unattended:
        for run in data["running"]:
            run["released"] = draw(st.booleans())
    return Problem.model_validate(data)


def test_travel_and_resources_are_declined():
    travel = next(s.problem for s in SCENARIOS if s.name == "travel_order_matters")
    microwave = next(s.problem for s in SCENARIOS if s.name == "shared_resource")
    assert not tabu.applies(travel)
    assert not tabu.applies(microwave)
    assert tabu.applies(microwave.replace(tasks=tuple(t.replace(resources=()) for t in microwave.tasks)))


def test_every_bank_scenario_it_takes_is_valid_and_no_shorter_than_its_optimum():
    taken = [s for s in SCENARIOS if tabu.applies(s.problem)]
    assert len(taken) >= 5
    for s in taken:
        found = searched(s.problem, greedy_entries(s.problem))
        assert span_of(s.problem, found) >= s.optimum - TOL, s.name


def test_five_tasks_on_one_agent_are_split_into_the_optimum_by_hand():
    problem, start = all_on_one_agent()  # 12 s on the human; the optimum 6 s (by hand)
    assert span_of(problem, searched(problem, start)) == 6.0


def test_an_unattended_part_frees_the_agent_but_not_the_successor_by_hand():
    # Boil (10 s, the last 8 unattended) then serve (2 s) after it; chop (6 s) has no
    # dependency. Started as chop, boil, serve on the human alone: 6 + 10 + 2 = 18 s.
    # Boil first frees the human at 2 s for chop (2-8) while the pot boils to 10; serve
    # then waits for the pot: 10 + 2 = 12 s, with no second agent.
    problem = Problem.model_validate(
        {
            "agents": [{"id": "h", "kind": "human"}],
            "tasks": [
                {"id": "boil", "duration": {"h": 10}, "unattended": 8},
                {"id": "chop", "duration": {"h": 6}},
                {"id": "serve", "duration": {"h": 2}},
            ],
            "deps": [["boil", "serve"]],
        }
    )
    start = [
        Entry(task="chop", agent="h", start=0, end=6),
        Entry(task="boil", agent="h", start=6, end=16),
        Entry(task="serve", agent="h", start=16, end=18),
    ]
    found = {e.task: e for e in searched(problem, start)}
    assert span_of(problem, list(found.values())) == 12.0
    assert (found["boil"].start, found["chop"].start, found["serve"].start) == (0.0, 2.0, 10.0)


def test_instant_tasks_at_one_time_keep_their_dependency_order():
    # "z" and "a" take no time and "z" comes before "a": both on the human at 0, read back
    # in the order of their ids they would form a cycle with the dependency.
    problem = Problem.model_validate(INSTANT_CHAIN)
    start = [
        Entry(task="z", agent="h", start=0, end=0),
        Entry(task="a", agent="h", start=0, end=0),
        Entry(task="b", agent="h", start=0, end=3),
        Entry(task="c", agent="h", start=3, end=6),
    ]
    found = {e.task: e for e in searched(problem, start, iterations=50)}  # valid, by the validator too
    assert found["z"].end <= found["a"].start and found["a"].end <= found["b"].start
    assert {found["b"].agent, found["c"].agent} == {"h", "r"}
    assert span_of(problem, list(found.values())) == 4.0  # b on the robot, c on the human


def test_the_same_seed_gives_the_same_schedule():
    problem = two_and_two(14, [["t0", "t4"], ["t1", "t5"], ["t4", "t8"], ["t2", "t9"], ["t9", "t13"]])
    start = greedy_entries(problem)
    runs = [searched(problem, start, seed=seed, iterations=60) for seed in (4, 4, 9)]
    assert runs[0] == runs[1]


@settings(max_examples=120, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(timed_problems())
def test_from_a_greedy_schedule_it_stays_valid_and_between_the_optimum_and_the_start(problem):
    optimum = exact_makespan(problem)
    if optimum is None or not problem.open_tasks():
        return
    found = searched(problem, greedy_entries(problem), seed=3, iterations=50)
    assert span_of(problem, found) >= optimum - TOL


@settings(max_examples=80, deadline=None, derandomize=True, suppress_health_check=list(HealthCheck))
@given(timed_problems(unattended=True))
def test_with_unattended_parts_and_released_processes_it_stays_valid(problem):
    if infeasibility_reason(problem) or any(problem.ready_time(r.agent) is None for r in problem.running):
        return  # no schedule exists (a task nobody available can do, or running on such an agent)
    searched(problem, greedy_entries(problem), seed=5, iterations=50)
