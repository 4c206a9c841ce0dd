"""Wrong answers the schedulers once gave, each with its optimum worked out by hand."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from heron.problem import Entry, Problem, Schedule, load_problem, schedule_violations
from heron.schedule import solve, solver_names
from heron.schedule.common import Clock, lower_bound
from heron.schedule.cpsat import LIGHT_SHARE, MAX_CIRCUIT_TASKS, _Model
from heron.schedule.greedy import greedy_entries
from heron.schedule.ortools_cp import cp_model
from tests.exact_reference import exact_makespan
from tests.scenarios import HR, INSTANT_CHAIN

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from instances import random_problem

DATA = Path(__file__).resolve().parent / "data"
EXACT = ("cpsat", "milp")  # exact on problems without travel


def check(problem: Problem, optimum: float, solver: str, exact: bool) -> None:
    """Valid (solve() validates), never better than the optimum, optimum hit when exact,
    OPTIMAL only at the optimum, lower bound never above it."""
    s = solve(problem, solver, time_limit=10)
    assert s.has_solution
    assert s.makespan >= optimum - 1e-3
    if exact:
        assert s.status == "OPTIMAL"
    if s.status == "OPTIMAL":
        assert s.makespan == pytest.approx(optimum, abs=1e-3)
    assert s.lower_bound <= optimum + 1e-3


def test_false_optimum_on_light_settings_with_a_hint():
    # OR-Tools 9.15 claimed 88.021 optimal here under one presolve round, no probing, no
    # linearisation and a hint (docs/upstream-cpsat-false-optimum.md); 87.88 is feasible and
    # every other setting proves it optimal.
    p = load_problem(DATA / "cpsat_false_optimum.json")
    s = solve(p, "cpsat", time_limit=10)
    assert s.status == "OPTIMAL"
    assert s.makespan == pytest.approx(87.88, abs=1e-3)
    assert s.lower_bound <= 87.88 + 1e-3


ZERO_TRAVEL_STOVE = Problem.model_validate(
    {
        "agents": [{"id": "h0", "kind": "human"}, {"id": "r0", "kind": "robot"}],
        "tasks": [
            {"id": "t0", "duration": {"h0": 0.5}},
            {"id": "t1", "duration": {"h0": 0.5, "r0": 1.3}, "resources": ["Stove"]},
            {"id": "t2", "duration": {"h0": 0.5}, "resources": ["Stove"]},
            {"id": "t3", "duration": {"h0": 0.5}, "resources": ["Stove"]},
            {"id": "t4", "duration": {"h0": 0.5, "r0": 0.5}, "resources": ["Stove"]},
        ],
        "deps": [["t0", "t2"], ["t1", "t2"], ["t0", "t3"], ["t1", "t3"]],
        "travel": {"r0": {"between": [["P0", "P1", 0.0]]}},  # a circuit for r0, no time
        "running": [{"task": "t0", "agent": "h0", "remaining": 0.25}],
    }
)


def test_no_false_optimum_with_a_circuit_and_no_linearization():
    # Found by the property test: CP-SAT (OR-Tools 9.15) without its linearization proved
    # 2.25 optimal for this model, in which it finds 2.0 once the assignment is fixed. By
    # hand: the stove holds t1-t4 one at a time, at least 4 x 0.5 = 2.0 s (2.8 s with t1 on
    # the robot), so 2.0 is a bound; the robot does t4 at 0-0.5, the human (busy with t0
    # until 0.25) t1 at 0.5-1.0, then t2 and t3: 2.0.
    s = solve(ZERO_TRAVEL_STOVE, "cpsat", time_limit=10)
    assert s.status == "OPTIMAL"
    assert s.makespan == pytest.approx(2.0, abs=1e-3)


def test_no_false_optimum_with_a_circuit_and_the_load_cuts():
    # Found by the property test: with the redundant load cuts in the model (and a circuit
    # for r1), OR-Tools 9.15 proved 2.40 optimal, with and without a hint, where 2.35 is
    # feasible in that model. By hand: h0 finishes t0 at 0.25 and t1..t3 wait for it; r1
    # does t1 at P0 (0.3 s away) at 0.75-1.25 after h0's t4 on the stove at 0.25-0.75, r0
    # does t2 at 1.25-1.75, h0 t3 at 1.75-2.35; the exhaustive search of
    # tests/exact_reference.py gives 2.35 too.
    p = Problem.model_validate(
        {
            "agents": [
                {"id": "h0", "kind": "human"},
                {"id": "r0", "kind": "robot"},
                {"id": "r1", "kind": "robot"},
            ],
            "tasks": [
                {"id": "t0", "duration": {"h0": 0.5}},
                {"id": "t1", "duration": {"r1": 0.5, "h0": 1.1}, "location": "P0", "resources": ["Stove"]},
                {"id": "t2", "duration": {"h0": 0.6, "r0": 0.5}, "resources": ["Stove"]},
                {"id": "t3", "duration": {"h0": 0.6}, "resources": ["Stove"]},
                {"id": "t4", "duration": {"h0": 0.5, "r0": 0.5, "r1": 0.5}, "resources": ["Stove"]},
            ],
            "deps": [["t0", "t1"], ["t0", "t2"], ["t1", "t2"], ["t0", "t3"], ["t1", "t3"], ["t0", "t4"]],
            "travel": {"r1": {"from_start": {"P0": 0.3}, "between": [["P0", "P1", 0.0]]}},
            "running": [{"task": "t0", "agent": "h0", "remaining": 0.25}],
        }
    )
    assert exact_makespan(p) == pytest.approx(2.35, abs=1e-6)
    s = solve(p, "cpsat", time_limit=10)
    assert s.status == "OPTIMAL"
    assert s.makespan == pytest.approx(2.35, abs=1e-3)


def test_no_false_optimum_from_presolve_with_a_running_task():
    # Found by the property test: OR-Tools 9.15's presolve (default settings, no travel)
    # proved a makespan of 2.85 optimal for this model, in which 2.25 is feasible. By hand:
    # the human ends t0 at 0.25, the robot does t1 at 0.25-0.75, the human t3 at 0.75-1.25
    # and t2 at 1.25-2.25, the robot t4 at 1.25-1.75: 2.25; the exhaustive search agrees.
    p = Problem.model_validate(
        {
            "agents": [{"id": "h0", "kind": "human"}, {"id": "r0", "kind": "robot"}],
            "tasks": [
                {"id": "t0", "duration": {"h0": 0.5}},
                {"id": "t1", "duration": {"r0": 0.5, "h0": 1.1}},
                {"id": "t2", "duration": {"h0": 1.0, "r0": 2.1}},
                {"id": "t3", "duration": {"h0": 0.5}},
                {"id": "t4", "duration": {"h0": 0.5, "r0": 0.5}},
            ],
            "deps": [["t0", "t1"], ["t0", "t2"], ["t1", "t2"], ["t0", "t3"], ["t1", "t3"], ["t0", "t4"],
                     ["t1", "t4"], ["t3", "t4"]],
            "running": [{"task": "t0", "agent": "h0", "remaining": 0.25}],
        }
    )  # fmt: skip
    assert exact_makespan(p) == pytest.approx(2.25, abs=1e-6)
    s = solve(p, "cpsat", time_limit=10)
    assert s.makespan == pytest.approx(2.25, abs=1e-3)
    assert s.status == "OPTIMAL"


LATE_HUMAN = Problem.model_validate(
    {
        "agents": HR,
        "tasks": [
            {"id": "A", "duration": {"human": 45}},
            {"id": "R", "duration": {"robot": 60}},
            {"id": "B", "duration": {"human": 5, "robot": 5}},
        ],
        "running": [{"task": "A", "agent": "human", "remaining": 40}],
        "available_from": {"human": 50},
    }
)


@pytest.mark.parametrize("solver", solver_names())
def test_running_task_on_an_agent_available_later(solver):
    # The human finishes A at 40 and is back at 50: B on the human 50-55, R on the robot
    # 0-60, so 60; B on the robot would end at 65.
    check(LATE_HUMAN, 60.0, solver, solver in EXACT)
    assert lower_bound(LATE_HUMAN) <= 60.0


@pytest.mark.parametrize("solver", solver_names())
def test_an_agent_that_joins_late_does_not_raise_the_bound(solver):
    # The robot comes at 1000 s; the human alone does the 10 s task: optimum 10.
    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [{"id": "t", "duration": {"human": 10, "robot": 1}}],
            "available_from": {"robot": 1000},
        }
    )
    check(p, 10.0, solver, solver in EXACT)
    assert lower_bound(p) <= 10.0


@pytest.mark.parametrize("solver", solver_names())
def test_resources_are_shared_by_all_agents(solver):
    # a and b both need the stove (10 s each); c is human-only, d robot-only (20 s each).
    # Human a 0-10 then c 10-30; robot d 0-20 then b 20-30: 30. Ignoring the stove gives
    # a and b side by side, which re-timed can end at 40.
    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [
                {"id": "a", "duration": {"human": 10, "robot": 10}, "resources": ["Stove"]},
                {"id": "b", "duration": {"human": 10, "robot": 10}, "resources": ["Stove"]},
                {"id": "c", "duration": {"human": 20}},
                {"id": "d", "duration": {"robot": 20}},
            ],
        }
    )
    check(p, 30.0, solver, solver in EXACT)


@pytest.mark.parametrize("solver", solver_names())
def test_a_task_after_two_running_tasks_waits_for_the_later(solver):
    # A ends at 10 (human), B at 20 (robot); C needs both: 20-25.
    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [
                {"id": "A", "duration": {"human": 12}},
                {"id": "B", "duration": {"robot": 30}},
                {"id": "C", "duration": {"human": 5, "robot": 5}},
            ],
            "deps": [["A", "C"], ["B", "C"]],
            "running": [  # the later one first: the earlier must not overwrite it
                {"task": "B", "agent": "robot", "remaining": 20},
                {"task": "A", "agent": "human", "remaining": 10},
            ],
        }
    )
    check(p, 25.0, solver, solver in EXACT)


@pytest.mark.parametrize("solver", solver_names())
def test_a_task_may_start_at_now_beside_a_running_task_left_to_run_on_its_own(solver):
    # The human's running "stew" has 4 s left, all of them unattended: the human is free
    # now and does "chop" (3 s) at once, 0-3; "serve" waits for both: 4-5. The validator
    # took the agent's tasks by start, then by id, and so put "chop" (also at 0) before
    # the running task and refused every scheduler's answer.
    p = Problem.model_validate(
        {
            "agents": [{"id": "human", "kind": "human"}],
            "tasks": [
                {"id": "stew", "duration": {"human": 6}, "unattended": 4},
                {"id": "chop", "duration": {"human": 3}},
                {"id": "serve", "duration": {"human": 1}},
            ],
            "deps": [["stew", "serve"], ["chop", "serve"]],
            "running": [{"task": "stew", "agent": "human", "remaining": 4}],
        }
    )
    check(p, 5.0, solver, solver in EXACT)


@pytest.mark.parametrize("solver", ["cpsat", "greedy"])
def test_more_travel_tasks_than_a_circuit_takes(solver):
    # 130 one-second robot tasks, alternating between P0 (reached from the start at once)
    # and P1, one second apart: all P0 tasks, one move, all P1 tasks: 131 s.
    n = MAX_CIRCUIT_TASKS + 10
    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [{"id": f"t{i}", "duration": {"robot": 1}, "location": f"P{i % 2}"} for i in range(n)],
            "travel": {"robot": {"between": [["P0", "P1", 1.0], ["P1", "P0", 1.0]]}},
        }
    )
    s = solve(p, solver, time_limit=3)  # solve() raises if travel is broken
    assert s.makespan >= n + 1 - 1e-3
    assert s.lower_bound <= n + 1 + 1e-3
    assert s.status == "FEASIBLE" or s.makespan == pytest.approx(n + 1)


def test_identical_agents_keep_the_optimum():
    # Three identical robots and one human; six 10 s tasks any robot can do and one 25 s
    # human-only task. Robots take two tasks each (20 s), the human its own: 25 s. The
    # symmetry breaking keeps one labelling of the robots; the optimum must stay 25.
    from heron.schedule.cpsat import identical_agents

    agents = [{"id": "human", "kind": "human"}] + [{"id": f"r{i}", "kind": "robot"} for i in range(3)]
    robots = {f"r{i}": 10 for i in range(3)}
    p = Problem.model_validate(
        {
            "agents": agents,
            "tasks": [{"id": f"t{i}", "duration": robots} for i in range(6)]
            + [{"id": "h", "duration": {"human": 25}}],
        }
    )
    assert identical_agents(p) == [["r0", "r1", "r2"]]
    s = solve(p, "cpsat", time_limit=10)
    assert s.status == "OPTIMAL" and s.makespan == pytest.approx(25.0)


def test_time_grid_is_the_step_of_every_time():
    from heron.schedule.cpsat import time_grid

    p = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [
                {"id": "A", "duration": {"human": 6.4, "robot": 25}},
                {"id": "B", "duration": {"robot": 6}},
            ],
        }
    )
    assert time_grid(p)[0] == 200  # gcd(6400, 25000, 6000) ms
    assert time_grid(p.replace(now=0.3))[0] == 100
    travel = {"robot": {"between": [["P0", "P1", 0.25]]}}
    assert time_grid(p.replace(travel=travel))[0] == 50
    # Only with every time a whole ms is the model (in ms) the problem itself, so that the
    # capped solve may fix the makespan at the cap.
    assert time_grid(p)[1] and time_grid(p.replace(travel=travel))[1]
    assert not time_grid(p.replace(now=0.0004))[1]


def objective(problem: Problem, schedule) -> tuple[float, int]:
    """The cpsat objective, worked out from its definition: the makespan, then the human vs
    robot busy time in whole seconds plus one per dependency whose ends switch agents."""
    agent = {e.task: e.agent for e in schedule.entries}
    busy = {"human": 0, "robot": 0}
    for e in schedule.entries:
        busy[problem.kind_of(e.agent)] += round(problem.task(e.task).duration[e.agent])
    switches = sum(agent[a] != agent[b] for a, b in problem.deps)
    return round(schedule.makespan, 3), abs(busy["human"] - busy["robot"]) + switches


@pytest.mark.parametrize("name", ["salad_problem.json", "random_14", "sub_ms"])
def test_the_capped_first_solve_keeps_the_objective(name, monkeypatch):
    # With the makespan capped at the bound first (the bound is the optimum on the salad; on
    # the random instance it is below it, so the capped model is infeasible) the answer has
    # the same objective as without that first solve.
    from heron.schedule.cpsat import CpSatScheduler

    if name == "random_14":
        p = random_problem(14, 1, 1, seed=3)  # bound 116.0, optimum 138.87
    elif name == "sub_ms":  # times off the ms grid: the capped solve keeps the makespan free
        salad = load_problem(Path(__file__).resolve().parents[1] / "examples" / "salad_problem.json")
        tasks = [t.replace(duration={a: d + 0.0004 for a, d in t.duration.items()}) for t in salad.tasks]
        p = salad.replace(tasks=tasks)
    else:
        p = load_problem(Path(__file__).resolve().parents[1] / "examples" / name)
    capped = solve(p, "cpsat", time_limit=10)
    monkeypatch.setattr(CpSatScheduler, "_tight_first", lambda *args: (None, args[2], None, None))
    plain = solve(p, "cpsat", time_limit=10)
    assert capped.status == plain.status == "OPTIMAL"
    assert objective(p, capped) == objective(p, plain)


# Tasks that take no time (tests.scenarios.INSTANT_CHAIN): read back by start and task id,
# a came before z on its agent, which the validator refused (cpsat, greedy, fifo) and the
# MILP's re-timing turned into a cycle.
@pytest.mark.parametrize("solver", solver_names())
def test_instant_tasks_in_a_chain(solver):
    p = Problem.model_validate(INSTANT_CHAIN)
    assert exact_makespan(p) == pytest.approx(4.0)
    check(p, 4.0, solver, solver in EXACT)


@pytest.mark.parametrize("solver", solver_names())
def test_instant_tasks_in_a_chain_from_the_command_line(solver, run_cli, tmp_path):
    path = tmp_path / "instant.json"
    path.write_text(Problem.model_validate(INSTANT_CHAIN).to_json())
    code, out, err = run_cli("solve", path, "--solver", solver, "--json")
    assert code == 0, err
    schedule = Schedule.model_validate(json.loads(out))
    assert schedule_violations(load_problem(path), schedule) == []
    assert schedule.makespan >= 4.0 - 1e-3
    assert schedule.status == "FEASIBLE" or schedule.makespan == pytest.approx(4.0)


# Variants, each optimum by hand (and by the exact search).
INSTANT_CASES = {
    # One robot: three instant tasks in a chain against the order of their ids, then 5 s.
    "chain_on_one_agent": (
        {
            "agents": [{"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "c1", "duration": {"r": 0}},
                {"id": "c2", "duration": {"r": 0}},
                {"id": "c3", "duration": {"r": 0}},
                {"id": "b", "duration": {"r": 5}},
            ],
            "deps": [["c3", "c2"], ["c2", "c1"], ["c1", "b"]],
        },
        5.0,
    ),
    # The chain crosses agents at one instant: y (human) after a (robot) after z (human),
    # then 2 s on the human; the human's z and y at 0 are ordered through the robot's a.
    "chain_across_agents": (
        {
            "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "y", "duration": {"h": 0}},
                {"id": "a", "duration": {"r": 0}},
                {"id": "z", "duration": {"h": 0}},
                {"id": "b", "duration": {"h": 2}},
            ],
            "deps": [["z", "a"], ["a", "y"], ["y", "b"]],
        },
        2.0,
    ),
    # After w (2 s, human) the robot does n (no place) and p (at P0, 1 s from its start)
    # at 2: the drive to P0 comes first, then p, then n; n first would leave p at 3.
    "travel_decides_the_order_at_one_instant": (
        {
            "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "w", "duration": {"h": 2}},
                {"id": "n", "duration": {"r": 0}},
                {"id": "p", "duration": {"r": 0}, "location": "P0"},
            ],
            "deps": [["w", "n"], ["w", "p"]],
            "travel": {"r": {"from_start": {"P0": 1.0}}},
        },
        2.0,
    ),
    # A chain of instants on a robot with travel: q at P0 (1 s from its start), s with no
    # place (which, as any such task, leaves the robot timed from its start pose), then t
    # at P1 (5 s from the start): 1 + 5 = 6 (u, instant too, fits anywhere). CP-SAT's
    # circuit once took q, t, u, s, all but q at 2: equal times hid that s -> t was taken
    # the wrong way round.
    "instant_chain_on_a_robot_with_travel": (
        {
            "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "u", "duration": {"r": 0}},
                {"id": "t", "duration": {"r": 0}, "location": "P1"},
                {"id": "s", "duration": {"r": 0}},
                {"id": "q", "duration": {"r": 0}, "location": "P0"},
                {"id": "w", "duration": {"h": 1}},
            ],
            "deps": [["q", "s"], ["s", "t"]],
            "travel": {"r": {"from_start": {"P0": 1.0, "P1": 5.0}, "between": [["P0", "P1", 1.0]]}},
        },
        6.0,
    ),
    # The human's running task (3 s left) holds it: the instant z waits for it, then the
    # robot's c (4 s): 7. Before the running task (at now) it would give 4.
    "instant_after_a_running_task": (
        {
            "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "b", "duration": {"h": 5}},
                {"id": "z", "duration": {"h": 0}},
                {"id": "c", "duration": {"r": 4}},
            ],
            "deps": [["z", "c"]],
            "running": [{"task": "b", "agent": "h", "remaining": 3}],
        },
        7.0,
    ),
    # A running task with no time left of its own but 0.25 s to go: the instant B after it.
    "instant_beside_a_running_instant": (
        {
            "agents": [{"id": "h", "kind": "human"}],
            "tasks": [{"id": "A", "duration": {"h": 0}}, {"id": "B", "duration": {"h": 0}}],
            "running": [{"task": "A", "agent": "h", "remaining": 0.25}],
        },
        0.25,
    ),
    # The human's running b holds the Stove for 5 s more: the robot's instant z on the
    # Stove waits for it, then c (4 s): 9.
    "instant_on_a_resource_after_a_running_holder": (
        {
            "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "b", "duration": {"h": 6}, "resources": ["Stove"]},
                {"id": "z", "duration": {"r": 0}, "resources": ["Stove"]},
                {"id": "c", "duration": {"r": 4}},
            ],
            "deps": [["z", "c"]],
            "running": [{"task": "b", "agent": "h", "remaining": 5}],
        },
        9.0,
    ),
    # Instant checks on the Knife between two 3 s knife tasks, on two agents, with travel:
    # k1 (human, P0), then the robot's instant q on the Knife at P1 (2 s from its start),
    # then k2 (robot, P1): 3 + 3 = 6.
    "instants_with_travel_and_a_resource_on_several_agents": (
        {
            "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
            "tasks": [
                {"id": "k2", "duration": {"r": 3}, "location": "P1", "resources": ["Knife"]},
                {"id": "q", "duration": {"r": 0, "h": 0}, "location": "P1", "resources": ["Knife"]},
                {"id": "k1", "duration": {"h": 3}, "location": "P0", "resources": ["Knife"]},
            ],
            "deps": [["k1", "q"], ["q", "k2"]],
            "travel": {"r": {"from_start": {"P1": 2.0}}, "h": {"between": [["P0", "P1", 4.0]]}},
        },
        6.0,
    ),
}


@pytest.mark.parametrize("solver", solver_names())
@pytest.mark.parametrize("case", list(INSTANT_CASES))
def test_instant_task_variants(case, solver):
    data, optimum = INSTANT_CASES[case]
    p = Problem.model_validate(data)
    assert exact_makespan(p) == pytest.approx(optimum)
    check(p, optimum, solver, solver in EXACT and not p.travel)


def test_the_validator_orders_tasks_at_one_instant_by_dependencies_and_travel():
    p = Problem.model_validate(INSTANT_CASES["travel_decides_the_order_at_one_instant"][0])
    entries = [
        Entry(task="w", agent="h", start=0, end=2),
        Entry(task="n", agent="r", start=2, end=2),
        Entry(task="p", agent="r", start=2, end=2, travel=1.0),
    ]
    schedule = Schedule(status="FEASIBLE", solver="hand", makespan=2.0, entries=tuple(entries))
    assert schedule_violations(p, schedule) == []  # p (with its drive) first, then n
    chain = Problem.model_validate(INSTANT_CASES["chain_on_one_agent"][0])
    entries = [Entry(task=t, agent="r", start=0, end=0) for t in ("c1", "c2", "c3")]
    entries.append(Entry(task="b", agent="r", start=0, end=5))
    schedule = Schedule(status="FEASIBLE", solver="hand", makespan=5.0, entries=tuple(entries))
    assert schedule_violations(chain, schedule) == []  # c3, c2, c1, then b: by the dependencies
    one = Problem.model_validate(
        {
            "agents": [{"id": "r", "kind": "robot"}],
            "tasks": [{"id": "b", "duration": {"r": 5}}, {"id": "z", "duration": {"r": 0}}],
        }
    )
    for at, valid in ((0.0, True), (2.0, False), (5.0, True)):  # an instant inside b is refused
        entries = [Entry(task="b", agent="r", start=0, end=5), Entry(task="z", agent="r", start=at, end=at)]
        schedule = Schedule(status="FEASIBLE", solver="hand", makespan=5.0, entries=tuple(entries))
        assert (schedule_violations(one, schedule) == []) is valid


@pytest.mark.parametrize("solver", ["cpsat", "greedy", "fifo", "capability", "layered-lp"])
def test_instant_tasks_in_a_medium_problem(solver):
    # 60 tasks on 5 agents (cpsat's list-schedule climb, tabu search and LNS), every
    # fourth task instant: the schedule is valid (solve validates) and within its bound.
    base = random_problem(60, 2, 3, seed=17)
    tasks = [
        t.replace(duration=dict.fromkeys(t.duration, 0.0)) if i % 4 == 0 else t
        for i, t in enumerate(base.tasks)
    ]
    p = base.replace(tasks=tasks)
    s = solve(p, solver, time_limit=2)
    assert s.has_solution
    assert s.lower_bound <= s.makespan + 1e-3


H = [{"id": "human", "kind": "human"}]

# Processes left to run on their own and unattended ends, each optimum by hand (and by the
# exact search).
UNATTENDED_CASES = {
    # A new user's re-plan (heron bench, pasta, at 83.263 s): the human slices (11.495 s
    # left) and has left the pot heating on its own (released, 84.203 s left). Nothing is
    # left to place: 83.263 + 84.203 = 167.466. CP-SAT took the released heating for an
    # instant on the human after the slicing, yet fixed at now: INFEASIBLE; so did the
    # MILP, which made the human do the slicing and the heating one after the other.
    "sliced_while_the_pot_heats": (
        {
            "agents": H,
            "tasks": [
                {"id": "slice_Tomato", "duration": {"human": 28.753}, "resources": ["Knife"]},
                {
                    "id": "Heat_Pot_by_StoveBurner",
                    "duration": {"human": 122.268},
                    "resources": ["StoveBurner|-00.04|+00.92|-02.37"],
                    "unattended": 120.0,
                },
            ],
            "now": 83.263,
            "running": [
                {"task": "slice_Tomato", "agent": "human", "remaining": 11.495},
                {"task": "Heat_Pot_by_StoveBurner", "agent": "human", "remaining": 84.203, "released": True},
            ],
        },
        167.466,
    ),
    # From now = 5: the human does a until 8 while the released heat ends at 6; b (2 s)
    # after heat waits for the human: 8-10.
    "new_work_after_the_running_task_not_the_process": (
        {
            "agents": H,
            "tasks": [
                {"id": "a", "duration": {"human": 10}},
                {"id": "heat", "duration": {"human": 10}, "unattended": 8.0},
                {"id": "b", "duration": {"human": 2}},
            ],
            "deps": [["heat", "b"]],
            "now": 5,
            "running": [
                {"task": "a", "agent": "human", "remaining": 3},
                {"task": "heat", "agent": "human", "remaining": 1.0, "released": True},
            ],
        },
        10.0,
    ),
    # Two processes left running (stew 6 s, rice 4 s) hold no agent: the human chops at
    # once, 0-3, and serves after the stew, 6-7. The MILP made the two overlap on the human.
    "two_processes_left_running_on_one_agent": (
        {
            "agents": H,
            "tasks": [
                {"id": "stew", "duration": {"human": 8}, "unattended": 7},
                {"id": "rice", "duration": {"human": 5}, "unattended": 5},
                {"id": "chop", "duration": {"human": 3}},
                {"id": "serve", "duration": {"human": 1}},
            ],
            "deps": [["stew", "serve"], ["chop", "serve"]],
            "running": [
                {"task": "stew", "agent": "human", "remaining": 6, "released": True},
                {"task": "rice", "agent": "human", "remaining": 4, "released": True},
            ],
        },
        7.0,
    ),
    # boil holds the human for its first 2 s: boil 0-10 (free at 2), chop 2-7, serve 10-11.
    # The MILP held the human for all of boil and proved 16 optimal (chop, boil, serve).
    "chop_while_it_boils": (
        {
            "agents": HR,
            "tasks": [
                {"id": "chop", "duration": {"human": 5}},
                {"id": "boil", "duration": {"human": 10}, "unattended": 8},
                {"id": "serve", "duration": {"human": 1, "robot": 3}},
            ],
            "deps": [["boil", "serve"], ["chop", "serve"]],
        },
        11.0,
    ),
    # fry frees the human after 1 s but holds the stove to its end: fry 0-4, warm 4-6 (or
    # warm first, 0-2, fry 2-6). Re-timing (the MILP, capability, layered-lp) put warm at 1,
    # while fry still held the stove.
    "the_stove_is_held_to_the_end": (
        {
            "agents": H,
            "tasks": [
                {"id": "fry", "duration": {"human": 4}, "unattended": 3, "resources": ["Stove"]},
                {"id": "warm", "duration": {"human": 2}, "resources": ["Stove"]},
            ],
        },
        6.0,
    ),
}


@pytest.mark.parametrize("solver", solver_names())
@pytest.mark.parametrize("case", list(UNATTENDED_CASES))
def test_unattended_and_released_variants(case, solver):
    data, optimum = UNATTENDED_CASES[case]
    p = Problem.model_validate(data)
    assert exact_makespan(p) == pytest.approx(optimum)
    check(p, optimum, solver, solver in EXACT)


def test_a_stalled_light_search_goes_on_with_probing():
    # chicken 1h1r FloorPlan24 at t = 0 with a slope prior mean of -0.5 (issue 18, session
    # 12): the light search (no LP, no probing) has the bound at the optimum but not a
    # schedule that meets it (the one stove's order of the pot's 122 s and the pan's 602 s).
    # Alone it ended FEASIBLE at 730.9 after 1.0 deterministic seconds (23 wall s); CP-SAT's
    # default parameters, a different search of the same model, prove the optimum at once.
    # CpSatScheduler must get there in its deterministic budget, not cut by the wall clock.
    p = load_problem(DATA / "cpsat_light_stall.json")
    lb = lower_bound(p, lp=False)
    reference = _Model(p, [], lb)
    reference.minimise_lexicographic(1, 1)
    solver = cp_model.CpSolver()
    solver.parameters.num_workers = 1
    solver.parameters.max_deterministic_time = 5.0
    assert solver.solve(reference.model) == cp_model.OPTIMAL
    optimum = solver.value(reference.makespan) / 1000
    # The light search alone, within the share the scheduler gives it, has not proved it.
    light = _Model(p, greedy_entries(p), lb)
    light.minimise_lexicographic(1, 1)
    status, _ = light.run(LIGHT_SHARE * 0.3, 1, 0, Clock(60.0), light=True, deterministic=True)
    assert status != cp_model.OPTIMAL
    s = solve(p, "cpsat", time_limit=0.3, reproducible=True)
    assert s.status == "OPTIMAL" and s.reason is None
    assert s.makespan == pytest.approx(optimum, abs=1e-3)
