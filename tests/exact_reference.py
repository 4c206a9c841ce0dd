"""An exact makespan by exhaustive search, written apart from HERON's schedulers.

It follows the validator's rules (heron.problem.schedule_violations) and nothing else:
a running task stays on its agent from `now` for its remaining time, and holds the agent
until the attended part of it is over (not at all once released: a process left to run
on its own); any other task starts no sooner than max(its agent's ready time, when the
agent's previous task frees it) plus the travel from the previous task's end location
(from the agent's start pose for its first task), after all its predecessors and after
the previous holder of each of its resources. A task frees its agent `unattended`
seconds before its end; it holds its resources to the end.

Search: tasks are placed one by one, each on a capable agent, at the earliest start the
rules allow given what is placed. Every schedule can be shifted left into one whose tasks,
taken by start time, are each placed at their earliest start, so only placement orders
with non-decreasing starts are explored (all durations positive); branches that already
end at or after the best makespan are cut.
"""

from __future__ import annotations

from heron.problem import Problem


def exact_makespan(problem: Problem) -> float | None:
    """The optimal makespan, or None when no schedule exists."""
    done = set(problem.done)
    open_ids = [t.id for t in problem.tasks if t.id not in done]
    preds: dict[str, set[str]] = {t: set() for t in open_ids}
    for a, b in problem.deps:
        if a not in done and b not in done:
            preds[b].add(a)
    ready = {a.id: problem.ready_time(a.id) for a in problem.agents}
    free: dict[str, float] = {}
    where: dict[str, str | None] = {}
    for a, r in ready.items():
        if r is not None:
            free[a], where[a] = r, None
    end: dict[str, float] = {}
    holder_free: dict[str, float] = {}
    for run in problem.running:
        task = problem.task(run.task)
        if ready[run.agent] is None:
            return None  # the validator refuses any task on a never-available agent
        end[run.task] = problem.now + run.remaining
        if not run.released:
            free[run.agent] = max(free[run.agent], problem.now + max(0.0, run.remaining - task.unattended))
            where[run.agent] = task.end_location
        for r in task.resources:
            if r in holder_free:
                return None  # two running tasks hold one unary resource at once
            holder_free[r] = end[run.task]
    todo = [t for t in open_ids if t not in end]
    best = [float("inf")]
    span = max([problem.now, *end.values()])

    def place(left: list[str], last_start: float, span: float) -> None:
        if span >= best[0]:
            return
        if not left:
            best[0] = span
            return
        for tid in left:
            if not preds[tid] <= end.keys():
                continue
            task = problem.task(tid)
            after = max(
                [0.0, *(end[p] for p in preds[tid]), *(holder_free.get(r, 0.0) for r in task.resources)]
            )
            for agent, seconds in task.duration.items():
                if agent not in free:
                    continue
                start = max(
                    after, free[agent] + problem.travel_time(agent, where[agent], task.start_location)
                )
                if start < last_start - 1e-9:
                    continue
                saved = (free[agent], where[agent], {r: holder_free.get(r) for r in task.resources})
                end[tid] = start + seconds
                free[agent], where[agent] = start + max(0.0, seconds - task.unattended), task.end_location
                for r in task.resources:
                    holder_free[r] = end[tid]
                place([t for t in left if t != tid], start, max(span, end[tid]))
                del end[tid]
                free[agent], where[agent] = saved[0], saved[1]
                for r, v in saved[2].items():
                    if v is None:
                        holder_free.pop(r, None)
                    else:
                        holder_free[r] = v

    place(todo, 0.0, span)
    return None if best[0] == float("inf") else best[0]
