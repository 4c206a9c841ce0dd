"""The work on a unary resource bounds the makespan, and CP-SAT's model sees a
resource's work whoever does each task (egg salad with 3 humans + 3 robots
stopped FEASIBLE at 117.68 s with a bound of 47.77 s: four 25 s slices share one knife)."""

from __future__ import annotations

import pytest

from heron.agents import Team, default_human, default_robot
from heron.api import decompose, estimate
from heron.problem import Problem
from heron.schedule.common import Clock, lower_bound
from heron.schedule.cpsat import _Model
from heron.schedule.ortools_cp import cp_model
from tests.exact_reference import exact_makespan

TWO = [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}]


def test_two_knife_tasks_take_the_knife_one_after_the_other():
    # two 10 s tasks either agent can do, both with the knife: 20 s (load and path say 10)
    tasks = [{"id": t, "duration": {"h": 10.0, "r": 10.0}, "resources": ["Knife"]} for t in ("a", "b")]
    p = Problem.model_validate({"agents": TWO, "tasks": tasks})
    assert lower_bound(p, lp=False) == pytest.approx(20.0)
    assert exact_makespan(p) == pytest.approx(20.0)


def test_egg_salad_three_and_three_is_bounded_by_the_knife():
    team = Team(
        agents=(
            *(default_human(f"human{i}") for i in (1, 2, 3)),
            *(default_robot(f"robot{i}") for i in (1, 2, 3)),
        )
    )
    p = estimate(decompose("make egg salad", "FloorPlan1"), "FloorPlan1", team).problem
    d = {t.id: min(t.duration.values()) for t in p.tasks}
    slices = [t for t in d if t.startswith("slice_")]
    assert len(slices) == 4 and all(p.task(t).resources == ("Knife",) for t in slices)
    # open the drawer, take the knife, the four slices on it, then one 'put in bowl'
    by_hand = d["open_Drawer"] + d["pickup_Knife"] + sum(d[t] for t in slices) + d["put_Egg_in_Bowl"]
    assert by_hand == pytest.approx(2.0 + 9.93 + 100.0 + 2.5, abs=0.01)
    assert lower_bound(p, lp=False) == pytest.approx(by_hand, abs=1e-3)  # it was 47.77


def test_cpsat_sees_the_knife_work_without_branching():
    # four knife tasks of 25 s (one 25-28 s on h2) for three people cannot end by 99.999 s:
    # with an interval per task on the knife CP-SAT proves it with no branch; with one
    # optional interval per (task, person) alone it needed 80 branches (OR-Tools 9.15)
    agents = [{"id": f"h{i}", "kind": "human"} for i in range(3)]
    tasks = [
        {"id": f"s{i}", "duration": {"h0": 25.0, "h1": 25.0, "h2": 25.0 + i}, "resources": ["Knife"]}
        for i in range(4)
    ]
    model = _Model.build(Problem.model_validate({"agents": agents, "tasks": tasks}), [], 0.0, Clock(10))
    assert model is not None
    model.minimise_makespan()
    model.set_makespan_domain(0, 99_999)
    status, solver = model.run(5.0, 1, 0, Clock(10), presolve=False, light=True)
    assert status == cp_model.INFEASIBLE
    assert solver.num_branches == 0
