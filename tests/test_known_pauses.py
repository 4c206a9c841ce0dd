"""The oracle's scheduler: a person's pause falls in their k-th task, and the plan knows it."""

import pytest

from heron.errors import SolverError
from heron.problem import Problem
from heron.schedule import solve
from heron.schedule.known_pauses import PROVEN


def _problem() -> Problem:
    """H (person only, 2 s) -> R (robot only, 1 s); X: 3 s for the person, 5 s for the robot."""
    return Problem.model_validate(
        {
            "agents": [{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}],
            "tasks": [
                {"id": "H", "duration": {"human": 2.0}},
                {"id": "R", "duration": {"robot": 1.0}},
                {"id": "X", "duration": {"human": 3.0, "robot": 5.0}},
            ],
            "deps": [["H", "R"]],
        }
    )


def test_without_a_pause_the_person_takes_x():
    # person H 0-2, X 2-5; robot R 2-3: makespan 5 (the robot's X would end at 5, R at 6).
    s = solve(_problem(), "cpsat", time_limit=1.0, reproducible=True)
    assert s.makespan == pytest.approx(5.0) and s.entry("X").agent == "human"


def test_a_pause_in_the_second_task_gives_x_to_the_robot():
    # Pause of 10 s in the person's 2nd task (k = 1): the person doing H and X ends at
    # 2 + 3 + 10 = 15; the robot doing X (0-5) and R (5-6) leaves the person one task,
    # so the pause never comes: 6.
    options = {"pauses": [["human", 1, 10.0]]}
    s = solve(_problem(), "cpsat", time_limit=1.0, options=options, reproducible=True)
    assert s.entry("X").agent == "robot" and s.entry("H").agent == "human"
    assert s.reason.startswith(PROVEN) and "makespan with the pauses 6.000 s" in s.reason
    assert s.makespan == pytest.approx(6.0)  # the same plan's times without the pause


def test_a_pause_in_the_first_task_falls_on_h_and_the_robot_takes_x():
    # k = 0: H is the person's only task or their first (X first would delay H and R more):
    # H 0-12, R 12-13; X on the robot 0-5: 13 (the person's X after H would end at 15).
    options = {"pauses": [["human", 0, 10.0]]}
    s = solve(_problem(), "cpsat", time_limit=1.0, options=options, reproducible=True)
    assert "makespan with the pauses 13.000 s" in s.reason and s.entry("X").agent == "robot"


def test_a_bad_known_pause_is_a_clear_error():
    with pytest.raises(SolverError, match=r"\[agent, k, seconds\]"):
        solve(_problem(), "cpsat", time_limit=1.0, options={"pauses": [["human", 1]]})
    with pytest.raises(SolverError, match="must be >= 0"):
        solve(_problem(), "cpsat", time_limit=1.0, options={"pauses": [["human", -1, 5.0]]})
