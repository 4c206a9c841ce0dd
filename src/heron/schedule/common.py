"""What every scheduler shares: the infeasibility pre-check and the lower bound."""

from __future__ import annotations

import networkx as nx

from heron.problem import Entry, Problem, Schedule


def infeasibility_reason(problem: Problem) -> str | None:
    """One line naming why no schedule can exist, or None when one may."""
    for task in problem.open_tasks():
        if not task.duration:
            agents = ", ".join(problem.agent_ids())
            return f"task {task.id!r}: no agent can do it (no duration for any of: {agents})"
        able = [a for a in task.duration if problem.ready_time(a) is not None]
        if not able:
            who = ", ".join(repr(a) for a in task.duration)
            return f"task {task.id!r}: only {who} can do it, and never available"
    return None


def infeasible(problem: Problem, solver: str, reason: str, seconds: float = 0.0) -> Schedule:
    return Schedule(status="INFEASIBLE", solver=solver, reason=reason, solve_seconds=seconds)


def fastest(problem: Problem, task_id: str) -> float:
    """The task's shortest duration over the agents that can ever do it."""
    running = {r.task: r.remaining for r in problem.running}
    if task_id in running:
        return running[task_id]
    task = problem.task(task_id)
    return min(d for a, d in task.duration.items() if problem.ready_time(a) is not None)


def lower_bound(problem: Problem) -> float:
    """Critical path with fastest agents, and average load; both from the earliest ready time."""
    tasks = problem.open_tasks()
    if not tasks:
        return problem.now
    ready = [r for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None]
    min(ready) if ready else problem.now
    g = nx.DiGraph()
    g.add_nodes_from(t.id for t in tasks)
    g.add_edges_from(problem.open_deps())
    finish: dict[str, float] = {}
    running = {r.task for r in problem.running}
    for tid in nx.topological_sort(g):
        task = problem.task(tid)
        if tid in running:
            base = problem.now
        else:
            able = [problem.ready_time(a) for a in task.duration if problem.ready_time(a) is not None]
            base = min(able)  # type: ignore[type-var]
        start = max([base, *(finish[p] for p in g.predecessors(tid))])
        finish[tid] = start + fastest(problem, tid)
    path = max(finish.values())
    busy = sum(fastest(problem, t.id) for t in tasks)
    usable = [(r, a) for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None]
    load = (busy + sum(r for r, _ in usable)) / max(1, len(usable))
    return max(path, load, problem.now)


def sequence_travel(problem: Problem, entries: list[Entry]) -> list[Entry]:
    """Fill each entry's `travel` from the agent's previous task (or its start pose)."""
    out: list[Entry] = []
    by_agent: dict[str, list[Entry]] = {}
    for e in sorted(entries, key=lambda e: (e.start, e.end, e.task)):
        by_agent.setdefault(e.agent, []).append(e)
    running = {r.task for r in problem.running}
    for agent, seq in by_agent.items():
        prev: str | None = None
        for e in seq:
            task = problem.task(e.task)
            travel = 0.0 if e.task in running else problem.travel_time(agent, prev, task.start_location)
            out.append(e.replace(travel=round(travel, 3)))
            prev = task.end_location
    return out
