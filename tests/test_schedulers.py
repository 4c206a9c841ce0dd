import pytest

from heron.problem import Problem, schedule_violations
from heron.schedule import get_scheduler, solve, solver_names
from tests.scenarios import HR, SCENARIOS


def exact(solver: str, problem: Problem) -> bool:
    """CP-SAT is exact; the paper's MILP only where there is no travel (it folds travel in)."""
    return solver == "cpsat" or (
        solver == "milp" and not any(problem.has_travel(a) for a in problem.agent_ids())
    )


@pytest.mark.parametrize("solver", solver_names())
@pytest.mark.parametrize("scenario", SCENARIOS, ids=lambda s: s.name)
def test_bank(solver, scenario):
    schedule = get_scheduler(solver).solve(scenario.problem, time_limit=10)
    assert schedule.has_solution
    assert schedule_violations(scenario.problem, schedule) == []
    if exact(solver, scenario.problem):
        assert schedule.status == "OPTIMAL"
        assert schedule.makespan == pytest.approx(scenario.optimum, abs=1e-3), scenario.why
    else:
        assert schedule.makespan >= scenario.optimum - 1e-3, scenario.why
    assert schedule.lower_bound is not None
    assert schedule.lower_bound <= scenario.optimum + 1e-3


@pytest.mark.parametrize("solver", solver_names())
def test_infeasible_is_explained_in_one_line(solver):
    nobody = Problem.model_validate({"agents": HR, "tasks": [{"id": "crack_Egg", "duration": {}}]})
    s = solve(nobody, solver)
    assert s.status == "INFEASIBLE"
    assert "crack_Egg" in s.reason and "no agent can do it" in s.reason
    never = Problem.model_validate(
        {"agents": HR, "tasks": [{"id": "t", "duration": {"robot": 1}}], "available_from": {"robot": None}}
    )
    s = solve(never, solver)
    assert s.status == "INFEASIBLE" and "'robot'" in s.reason and "never available" in s.reason


def test_unknown_solver_lists_the_registry():
    from heron.errors import SolverError

    with pytest.raises(SolverError, match="unknown solver 'gurobi'; available: ") as info:
        get_scheduler("gurobi")
    for name in ("cpsat", "milp", "greedy", "fifo", "capability", "layered-lp"):
        assert name in str(info.value)


def test_solve_takes_a_scheduler_object_and_refuses_anything_else():
    from heron.errors import ScheduleError, SolverError
    from heron.problem import Schedule

    scenario = SCENARIOS[0]
    by_object = solve(scenario.problem, get_scheduler("cpsat"), time_limit=5)
    assert by_object.makespan == pytest.approx(solve(scenario.problem, "cpsat", time_limit=5).makespan)

    class Invalid:  # answers a schedule the validator must refuse: nothing scheduled
        def solve(self, problem, time_limit, hint=None):  # noqa: ARG002 (the Scheduler signature)
            return Schedule(solver="invalid", status="FEASIBLE", makespan=0.0, entries=[])

    with pytest.raises(ScheduleError, match="scheduled 0 times"):  # the object's answer is validated too
        solve(scenario.problem, Invalid())
    with pytest.raises(SolverError, match=r"registered name.*got int"):
        solve(scenario.problem, 3)
    with pytest.raises(SolverError, match="configure the CpSatScheduler object"):
        solve(scenario.problem, get_scheduler("cpsat"), reproducible=True)
