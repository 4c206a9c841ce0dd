"""Estimators: from a grounded task graph to a Problem (durations, capability, travel)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Protocol

from heron.agents import Team
from heron.model import Frozen
from heron.problem import Problem
from heron.registry import Entry, Registry
from heron.scene import Scene
from heron.tasks import TaskGraph


class Note(Frozen):
    """Why a task may or may not go to an agent, and where its duration comes from."""

    task: str
    agent: str
    capable: bool
    reason: str
    seconds: float | None = None
    parts: tuple[tuple[str, float], ...] = ()


class Estimate(Frozen):
    """An estimator's answer: the scheduling problem plus its explanation."""

    problem: Problem
    notes: tuple[Note, ...]
    work_area: str
    locations: dict[str, tuple[str, str]]


#: Where the capability rules live, as a user finds them in an installed HERON.
RULES = "heron/data/capability_rules.yaml"


def nobody_can(est: Estimate, tasks: Iterable[str] | None = None, fix: str | None = None) -> str | None:
    """Why no agent of the team can do the first of `tasks` (default: all) that none may do:
    each agent's reason (the capability rule of `data/capability_rules.yaml`, or the arm's
    reach) and the fix, naming the kinds of agent the rules allow it. None when every task
    has a capable agent. The solver alone can only say "no duration for any of: r1".
    `fix` replaces the advice (which speaks of a team file)."""
    from heron.agents import default_human, default_robot
    from heron.estimate.physics import capability_rule
    from heron.tasks import SubTask

    wanted = None if tasks is None else set(tasks)
    by_task: dict[str, list[Note]] = {}
    for n in est.notes:
        if wanted is None or n.task in wanted:
            by_task.setdefault(n.task, []).append(n)
    for task, notes in by_task.items():
        if any(n.capable for n in notes):
            continue
        why = "; ".join(f"{n.agent}: {n.reason}" for n in notes)
        sub = SubTask.parse(task)
        allowed = [a.kind for a in (default_human(), default_robot()) if capability_rule(sub, a) is None]
        if fix is not None:
            pass
        elif not allowed:
            fix = "no kind of agent may do it: remove the step from the goal"
        elif all(n.reason.startswith("rule: ") for n in notes):
            fix = f"add a {' or a '.join(allowed)} to the team file ({RULES} allows it)"
        else:
            kinds = " or a ".join(allowed)
            fix = f"add a {kinds} to the team file, or give the robot's arm a longer max_reach"
        return f"task {task!r}: no agent of the team can do it ({why}); {fix}"
    return None


class Estimator(Protocol):
    """Anything that turns a task graph into a Problem for a team in a scene."""

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate: ...


#: Every estimator by name; plug-ins: `ESTIMATORS.register()` or the `heron.estimators` group.
ESTIMATORS: Registry[Estimator] = Registry(
    "estimator",
    {
        "physics": "heron.estimate.physics:PhysicsEstimator",
        "commonsense": "heron.estimate.reference:CommonSenseEstimator",
        "truth": "heron.estimate.reference:TruthEstimator",
        "llm": Entry("heron.estimate.llm:LLMEstimator", extra="llm"),
    },
    group="heron.estimators",
)
