"""A bank of small scheduling instances with optimal makespans worked out by hand.

Every scheduler is run on every instance; exact solvers must hit the optimum,
heuristics must be valid and no better than it (that would disprove the optimum).
"""

from __future__ import annotations

import json
from dataclasses import dataclass

from heron.problem import Entry, Problem
from tests.conftest import EXAMPLES

HR = [{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}]


@dataclass(frozen=True)
class Scenario:
    name: str
    problem: Problem
    optimum: float
    why: str


def _p(**data) -> Problem:
    return Problem.model_validate(data)


SCENARIOS = [
    Scenario(
        "salad_paper_times",
        Problem.model_validate(json.loads((EXAMPLES / "salad_problem.json").read_text())),
        87.6,
        "a knife (6.4 s) must come before any slice; the human does all three 25 s slices in a row; "
        "the last slice's put takes 6.2 s: 6.4 + 75 + 6.2 = 87.6, and the robot fetching the knife "
        "while the human fetches a 6.0 s ingredient achieves it",
    ),
    Scenario(
        "two_parallel_chains",
        _p(
            agents=HR,
            tasks=[
                {"id": "a", "duration": {"human": 3, "robot": 3}},
                {"id": "b", "duration": {"human": 4, "robot": 4}},
                {"id": "c", "duration": {"human": 2, "robot": 2}},
                {"id": "d", "duration": {"human": 5, "robot": 5}},
            ],
            deps=[["a", "b"], ["c", "d"]],
        ),
        7.0,
        "chains a-b (7) and c-d (7) run on one agent each",
    ),
    Scenario(
        "capability_forces_serial",
        _p(
            agents=HR,
            tasks=[
                {"id": "a", "duration": {"human": 4}},
                {"id": "b", "duration": {"human": 6}},
                {"id": "c", "duration": {"human": 1, "robot": 9}},
            ],
        ),
        10.0,
        "a and b are human-only (10 s in all); c goes to the robot (9 s) in parallel",
    ),
    Scenario(
        "robot_late",
        _p(
            agents=HR,
            tasks=[
                {"id": "a", "duration": {"human": 5, "robot": 5}},
                {"id": "b", "duration": {"human": 5, "robot": 5}},
            ],
            available_from={"robot": 3.0},
        ),
        8.0,
        "human does one task (0-5), the robot the other from t=3 (3-8); one agent alone needs 10",
    ),
    Scenario(
        "travel_order_matters",
        _p(
            agents=[{"id": "robot", "kind": "robot"}],
            tasks=[
                {"id": "at_A", "duration": {"robot": 1}, "location": "A"},
                {"id": "at_B", "duration": {"robot": 1}, "location": "B"},
                {"id": "at_C", "duration": {"robot": 1}, "location": "C"},
            ],
            travel={
                "robot": {
                    "from_start": {"A": 1, "B": 5, "C": 9},
                    "between": [
                        ["A", "B", 4],
                        ["B", "A", 4],
                        ["B", "C", 4],
                        ["C", "B", 4],
                        ["A", "C", 8],
                        ["C", "A", 8],
                    ],
                }
            },
        ),
        12.0,
        "places on a line S-A-B-C: A, B, C in order costs 1 + 4 + 4 s of travel and 3 s of work = 12; "
        "every other order is longer (A, C, B: 1 + 8 + 4 + 3 = 16)",
    ),
    Scenario(
        "shared_resource",
        _p(
            agents=HR,
            tasks=[
                {"id": "heat1", "duration": {"human": 6, "robot": 6}, "resources": ["Microwave"]},
                {"id": "heat2", "duration": {"human": 6, "robot": 6}, "resources": ["Microwave"]},
            ],
        ),
        12.0,
        "two agents but one microwave: the heats cannot overlap",
    ),
    Scenario(
        "replan_running_done",
        _p(
            agents=HR,
            tasks=[
                {"id": "a", "duration": {"human": 2, "robot": 2}},
                {"id": "b", "duration": {"human": 4, "robot": 4}},
                {"id": "c", "duration": {"human": 3, "robot": 3}},
                {"id": "d", "duration": {"human": 1}},
            ],
            deps=[["a", "b"], ["b", "d"], ["c", "d"]],
            now=10.0,
            done=["a"],
            running=[{"task": "b", "agent": "robot", "remaining": 1.5}],
            available_from={"human": 20.0},
        ),
        21.0,
        "b stays on the robot until 11.5; c goes to the robot (11.5-14.5); d is human-only and the "
        "human is back only at 20, so d runs 20-21",
    ),
]


def all_on_one_agent() -> tuple[Problem, list[Entry]]:
    """Two agents that can do every task, 3 + 3 + 2 + 2 + 2 = 12 s of work, and a start with
    everything on the human one after another (12 s). The optimum, by hand: 3 + 3 on one
    agent and 2 + 2 + 2 on the other, 6 s, which is also the lower bound (12 s / 2 agents)."""
    sizes = {"a": 3.0, "b": 3.0, "c": 2.0, "d": 2.0, "e": 2.0}
    problem = _p(
        agents=[{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}],
        tasks=[{"id": t, "duration": {"human": d, "robot": d}} for t, d in sizes.items()],
    )
    start, t = [], 0.0
    for task, d in sizes.items():
        start.append(Entry(task=task, agent="human", start=t, end=t + d))
        t += d
    return problem, start


#: Tasks that take no time: "z" and "a" are instant, z before a, then b. b on the robot
#: (4 s) beside c on the human (3 s): 4 s; b on the human and c on the robot: 5 s; both on
#: the human: 6 s. The optimum, by hand: 4 s.
INSTANT_CHAIN = {
    "agents": [{"id": "h", "kind": "human"}, {"id": "r", "kind": "robot"}],
    "tasks": [
        {"id": "z", "duration": {"h": 0, "r": 0}},
        {"id": "a", "duration": {"h": 0, "r": 0}},
        {"id": "b", "duration": {"h": 3, "r": 4}},
        {"id": "c", "duration": {"h": 3, "r": 5}},
    ],
    "deps": [["z", "a"], ["a", "b"]],
}


def two_and_two(tasks: int, deps: list[list[str]]) -> Problem:
    """A 2-human, 2-robot team and `tasks` tasks t0, t1, ... of 1-5 s that differ by agent."""
    agents = ["h1", "h2", "r1", "r2"]
    return _p(
        agents=[{"id": a, "kind": "human" if a[0] == "h" else "robot"} for a in agents],
        tasks=[
            {"id": f"t{i}", "duration": {a: 1.0 + (i * 7 + k * 3) % 5 for k, a in enumerate(agents)}}
            for i in range(tasks)
        ],
        deps=deps,
    )
