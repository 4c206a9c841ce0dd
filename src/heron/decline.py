"""Declined tasks: what a person will not do, and what to ask when nobody else can.

A person may decline a task ("not me"); it leaves them for the rest of the session
(until they take it back) and the re-plan gives it to another capable agent. When no
other agent can do it, the Session does not fail silently: it holds the task and
everything after it, and asks whether to drop the part of the goal that needs it.
`goal_without` works out that part by running the rest of the plan on a copy of the
world: the goal conditions the remaining tasks can no longer meet. Answered 'drop', the
rest of the goal is planned again like an instruction's (`Session.work_out`), so the
steps that only served the dropped part (`only_serving`: the tomato's fetch) go too.
"""

from __future__ import annotations

import networkx as nx

from heron.model import Frozen
from heron.tasks import TaskGraph
from heron.world import World


class Question(Frozen):
    """A question the session waits on: drop `tasks` and `conditions`, or keep the task."""

    task: str
    agent: str
    text: str
    tasks: tuple[str, ...]
    conditions: tuple[str, ...]


def blocked_by(graph: TaskGraph, task: str, started: set[str]) -> list[str]:
    """`task` and every task after it that has not started, in graph order."""
    after = nx.descendants(graph.digraph(), task) | {task}
    return [t for t in graph.ids() if t in after and t not in started]


def only_serving(graph: TaskGraph, drop: list[str], started: set[str]) -> list[str]:
    """The tasks not started whose every later task is in `drop`: they only served that part
    (the tomato's fetch when its slicing is dropped), so dropping it drops them too."""
    digraph, gone = graph.digraph(), set(drop)
    serving: set[str] = set()
    for tid in reversed(list(nx.topological_sort(digraph))):
        after = set(digraph.successors(tid))
        if tid not in gone and tid not in started and after and after <= gone | serving:
            serving.add(tid)
    return [t for t in graph.ids() if t in serving]


def goal_without(
    graph: TaskGraph, world: World, drop: list[str], done: set[str]
) -> tuple[TaskGraph, list[str]]:
    """The graph without `drop`, its goal without the conditions that needed them; and those conditions.

    `world` is the current state (done tasks applied), `done` the finished tasks. The
    effects of every other task that stays (running ones included) are applied in
    dependency order on a copy; each goal condition the copy does not meet is dropped.
    """
    what_if = world.copy()
    gone = set(drop)
    for tid in nx.topological_sort(graph.digraph()):
        if tid not in gone and tid not in done:
            what_if.finish(graph.get(tid))
    goal = graph.goal
    unmet = what_if.unmet(goal)
    tasks = tuple(t for t in graph.tasks if t.id not in gone)
    deps = tuple((a, b) for a, b in graph.deps if a not in gone and b not in gone)
    if goal is not None:
        kept = tuple(c for c in goal.conditions if str(c) not in unmet)
        lost = {c.obj for c in goal.conditions if str(c) in unmet}
        goal = goal.replace(conditions=kept, items=tuple(i for i in goal.items if i not in lost))
    return TaskGraph(tasks=tasks, deps=deps, goal=goal), unmet


def question_text(
    task: str,
    person: str,
    reasons: list[str],
    tasks: list[str],
    conditions: list[str],
    serving: list[str],
) -> str:
    """Plain words: who declined what, why nobody else can, and what dropping it would cost.

    It asks the two answers the console's buttons give ("Drop that part", "I will do it
    after all"); `person` is how the person is named ("the person", "the person 'ann'");
    `serving` the tasks that only served that part (`only_serving`), dropped with it."""
    why = "; ".join(reasons) if reasons else "no other agent can do it"
    lose = ", ".join(conditions) if conditions else "nothing the goal asks for"
    also = [t for t in tasks if t != task]
    after = f" and what waits on it ({', '.join(also)})" if also else ""
    before = f" and what only served it ({', '.join(serving)})" if serving else ""
    return (
        f"{person[:1].upper()}{person[1:]} declined {task}, and nobody else can do it ({why}). "
        f"Drop that part of the goal ({task}{after}{before}), giving up: {lose}? "
        f"Or will {person} do it after all?"
    )
