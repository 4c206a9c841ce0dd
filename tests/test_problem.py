import json

import pytest

from heron.errors import ProblemError
from heron.problem import Entry, Problem, Schedule, load_problem, schedule_violations
from tests.conftest import EXAMPLES
from tests.scenarios import HR


def _problem(**extra) -> Problem:
    data = {
        "agents": HR,
        "tasks": [
            {"id": "a", "duration": {"human": 2, "robot": 3}, "location": "A"},
            {"id": "b", "duration": {"human": 4}, "location": ["A", "B"], "resources": ["Knife"]},
            {"id": "c", "duration": {"human": 1, "robot": 1}, "location": "B", "resources": ["Knife"]},
        ],
        "deps": [["a", "b"]],
        "travel": {"robot": {"from_start": {"A": 1.0}, "between": [["A", "B", 2.0]]}},
    }
    data.update(extra)
    return Problem.model_validate(data)


def _sched(*entries) -> Schedule:
    es = tuple(Entry(task=t, agent=a, start=s, end=e, travel=tr) for t, a, s, e, tr in entries)
    return Schedule(status="FEASIBLE", makespan=max(e.end for e in es), solver="test", entries=es)


def test_design_file_format_example_loads(tmp_path):
    path = tmp_path / "p.json"
    path.write_text(
        json.dumps(
            {
                "agents": HR,
                "tasks": [
                    {
                        "id": "pickup_Knife",
                        "duration": {"human": 6.4, "robot": 6.4},
                        "location": "Knife|-01.68|+00.79|-00.24",
                    },
                    {"id": "slice_Lettuce", "duration": {"human": 25.0}},
                ],
                "deps": [["pickup_Knife", "slice_Lettuce"]],
                "travel": {
                    "robot": {
                        "from_start": {"Knife|-01.68|+00.79|-00.24": 3.1},
                        "between": [["Knife|-01.68|+00.79|-00.24", "Bowl|+00.27|+01.10|-00.75", 4.5]],
                    }
                },
                "available_from": {"human": 0.0},
                "now": 0.0,
                "done": [],
                "running": [],
            }
        )
    )
    p = load_problem(path)
    assert p.travel_time("robot", None, "Knife|-01.68|+00.79|-00.24") == 3.1
    assert p.travel_time("robot", "Knife|-01.68|+00.79|-00.24", "Bowl|+00.27|+01.10|-00.75") == 4.5
    assert p.travel_time("robot", "Bowl|+00.27|+01.10|-00.75", "Knife|-01.68|+00.79|-00.24") == 0.0
    assert load_problem(EXAMPLES / "salad_problem.json").task("slice_Apple").duration == {"human": 25.0}


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ('{"agents": [{"id": "h", "kind": "human"}], "tasks": [], "colour": 1}', "unknown key"),
        (
            '{"agents": [{"id": "h", "kind": "human"}], "tasks": [{"id": "a", "duration": {"x": 1}}]}',
            "unknown agent 'x'",
        ),
        (
            '{"agents": [{"id": "h", "kind": "human"}], "tasks": [{"id": "a", "duration": {"h": 1}}], '
            '"deps": [["a", "a"]]}',
            "cycle",
        ),
        (
            '{"agents": [{"id": "h", "kind": "human"}], "tasks": [{"id": "a", "duration": {"h": 1}}], '
            '"deps": [["a", "zz"]]}',
            "unknown task 'zz'",
        ),
        ('{"agents": [', "malformed JSON at line 1"),
        (
            '{"agents": [{"id": "h", "kind": "human"}], "tasks": [{"id": "a", "duration": {"h": -1}}]}',
            "negative",
        ),
        (
            '{"agents": [{"id": "h", "kind": "human"}, {"id": "h", "kind": "robot"}], "tasks": []}',
            "agent id 'h' appears twice",
        ),
        (
            '{"agents": [{"id": "h", "kind": "human"}], "tasks": [{"id": "a", "duration": {"h": 1}}, '
            '{"id": "b", "duration": {"h": 1}}], "running": [{"task": "a", "agent": "h", "remaining": 1}, '
            '{"task": "b", "agent": "h", "remaining": 1}]}',
            "agent 'h' has two running tasks",
        ),
    ],
)
def test_bad_problem_files_name_the_problem(tmp_path, text, fragment):
    path = tmp_path / "p.json"
    path.write_text(text)
    with pytest.raises(Exception) as err:
        load_problem(path)
    assert fragment in str(err.value)
    assert isinstance(err.value, ProblemError) or "malformed" in str(err.value)


def test_validator_accepts_a_correct_schedule():
    s = _sched(("a", "human", 0, 2, 0), ("b", "human", 2, 6, 0), ("c", "robot", 7, 8, 1))
    assert schedule_violations(_problem(), s) == []


@pytest.mark.parametrize(
    ("entries", "fragment"),
    [
        ([("a", "human", 0, 2, 0), ("b", "human", 2, 6, 0)], "'c' is scheduled 0 times"),
        ([("a", "human", 0, 2, 0), ("b", "robot", 2, 6, 0), ("c", "human", 6, 7, 0)], "who cannot do it"),
        ([("a", "human", 0, 2, 0), ("b", "human", 1, 5, 0), ("c", "robot", 7, 8, 1)], "dependency"),
        ([("a", "human", 0, 3, 0), ("b", "human", 3, 7, 0), ("c", "robot", 7, 8, 1)], "lasts 3.000 s"),
        (
            [("a", "robot", 0.5, 3.5, 0.5), ("b", "human", 4, 8, 0), ("c", "human", 8, 9, 0)],
            "needs 1.000 s to reach",
        ),
        ([("a", "human", 0, 2, 0), ("b", "human", 2, 6, 0), ("c", "human", 5, 6, 0)], "before the previous"),
        ([("a", "human", 0, 2, 0), ("b", "human", 2, 6, 0), ("c", "robot", 5, 6, 1)], "resource 'Knife'"),
    ],
)
def test_validator_catches_each_rule(entries, fragment):
    problems = schedule_violations(_problem(), _sched(*entries))
    assert any(fragment in p for p in problems), problems


def test_validator_checks_availability_and_running():
    p = _problem(available_from={"robot": 5.0})
    s = _sched(("a", "human", 0, 2, 0), ("b", "human", 2, 6, 0), ("c", "robot", 4, 5, 1))
    assert any("before 'robot' is available" in v for v in schedule_violations(p, s))
    p = _problem(now=1.0, running=[{"task": "a", "agent": "robot", "remaining": 1.0}])
    s = _sched(("a", "human", 1, 3, 0), ("b", "human", 3, 7, 0), ("c", "robot", 7, 8, 0))
    assert any("must stay on 'robot'" in v for v in schedule_violations(p, s))


def test_problem_consistency_rules():
    with pytest.raises(ValueError, match="done but its predecessor"):
        _problem(done=["b"])
    with pytest.raises(ValueError, match="running before its predecessor"):
        _problem(running=[{"task": "b", "agent": "human", "remaining": 1}])
    with pytest.raises(ValueError, match="who cannot do it"):
        _problem(done=["a"], running=[{"task": "b", "agent": "robot", "remaining": 1}])


@pytest.mark.parametrize("field", ["makespan", "lower_bound", "solve_seconds"])
def test_a_schedule_copy_is_validated_like_a_new_one(field):
    """`replace()` returns a validated copy: a negative makespan, bound or solve time is refused."""
    from pydantic import ValidationError

    schedule = Schedule(status="FEASIBLE", makespan=3.0, lower_bound=2.0, solver="cpsat")
    assert schedule.replace(**{field: 1.0}).model_dump()[field] == 1.0
    with pytest.raises(ValidationError, match=field):
        schedule.replace(**{field: -5.0})


def test_a_task_with_nothing_unattended_frees_its_agent_at_its_end_despite_rounding():
    """5.783 + 9.934 is 15.716999999999999 in floating point: the pickup ending at 15.717
    (FloorPlan1's pickup_Knife) frees its agent at 15.717, not 2e-15 s earlier (the Gantt
    called it unattended); a pot boiling 10 of its 30 s frees its agent at 20 + 1.5 = 21.5."""
    problem = Problem.model_validate(
        {
            "agents": HR,
            "tasks": [
                {"id": "pickup_Knife", "duration": {"human": 9.934}},
                {"id": "boil_Water", "duration": {"human": 30.0}, "unattended": 10.0},
            ],
        }
    )
    assert 5.783 + 9.934 < 15.717  # the rounding the tolerance absorbs
    pickup = Entry(task="pickup_Knife", agent="human", start=5.783, end=15.717)
    assert problem.free_of(pickup) == 15.717
    boil = Entry(task="boil_Water", agent="human", start=1.5, end=31.5)
    assert problem.free_of(boil) == 21.5
