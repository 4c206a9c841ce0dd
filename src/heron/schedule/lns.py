"""Large-neighbourhood search: re-solve part of a schedule with CP-SAT, keep the rest's agents.

Each step frees a neighbourhood of the incumbent (a window of consecutive tasks by start,
the tasks of a few agents with the last-finishing one first, or a random set) and fixes
every other task to its incumbent agent. That restricted Problem (the other tasks made
capable of their own agent only) is a valid Problem whose schedules are all schedules of
the original, so a step can never return an invalid one; CP-SAT re-solves it for the
makespan (all start times free, hinted with the incumbent, which is a solution of it) in
a small model: one interval per fixed task instead of one per capable agent. A step that
is no worse is kept (plateau moves); the neighbourhood grows after a step proven optimal
and shrinks after one cut by its time limit. Random choices come from a seeded
`numpy.random.Generator`: the same seed gives the same sequence of neighbourhoods.
"""

from __future__ import annotations

import numpy as np

from heron.problem import Entry, Problem
from heron.schedule.common import Clock, sequence_travel, span_of

#: A step's CP-SAT limit (s), the neighbourhood's first size as a share of the movable
#: tasks, its bounds, and its growth/shrink factors.
STEP_SECONDS = 0.08
FIRST_SHARE, MIN_SIZE = 0.2, 4
GROW, SHRINK = 1.15, 0.8
#: Seconds a step needs at least (build and load of the sub-model).
MIN_STEP_LEFT = 0.02


def improve(
    problem: Problem, entries: list[Entry], lb: float, clock: Clock, seconds: float, seed: int
) -> list[Entry]:
    """The best schedule found from `entries` within `seconds` of `clock`."""
    from heron.schedule.cpsat import ms  # cpsat imports this module on use

    running = {r.task for r in problem.running}
    movable = [t.id for t in problem.open_tasks() if t.id not in running and len(t.duration) > 1]
    if len(movable) < 2:
        return entries
    rng = np.random.default_rng(seed)
    stop = clock.elapsed() + seconds
    best, span = entries, span_of(problem, entries)
    size = max(MIN_SIZE, round(FIRST_SHARE * len(movable)))
    step = 0
    while stop - clock.elapsed() > MIN_STEP_LEFT and ms(span) > ms(lb):
        free = neighbourhood(best, movable, min(size, len(movable)), rng, step)
        seconds_left = min(STEP_SECONDS, stop - clock.elapsed())
        found, proven = _step(problem, best, free, lb, seconds_left, clock, seed + step)
        if found is not None and span_of(problem, found) <= span:
            best, span = found, span_of(problem, found)
        size = min(len(movable), round(size * GROW) + 1) if proven else max(MIN_SIZE, round(size * SHRINK))
        step += 1
    return best


def neighbourhood(
    entries: list[Entry], movable: list[str], size: int, rng: np.random.Generator, step: int
) -> set[str]:
    """`size` movable tasks to free: by turns a window in start order, a few agents' tasks
    (the one that finishes last first, half of the time), or a random set."""
    by_task = {e.task: e for e in entries}
    kind = step % 3
    if kind == 0:
        order = sorted(movable, key=lambda t: (by_task[t].start, t))
        first = int(rng.integers(0, len(order) - size + 1))
        return set(order[first : first + size])
    if kind == 1:
        agents = sorted({e.agent for e in entries})
        rng.shuffle(agents)
        if rng.random() < 0.5:
            last = max(entries, key=lambda e: (e.end, e.task)).agent
            agents.remove(last)
            agents.insert(0, last)
        chosen: list[str] = []
        mine = {a: [t for t in movable if by_task[t].agent == a] for a in agents}
        for a in agents:
            chosen += mine[a]
            if len(chosen) >= size:
                break
        return set(chosen[:size]) if len(chosen) > size else set(chosen)
    return {str(t) for t in rng.choice(movable, size=size, replace=False)}


def _step(
    problem: Problem, best: list[Entry], free: set[str], lb: float, seconds: float, clock: Clock, seed: int
) -> tuple[list[Entry] | None, bool]:
    """CP-SAT on `problem` with every task outside `free` fixed to its agent in `best`:
    (its schedule if it found one no longer than `best`, whether it proved it optimal)."""
    from heron.schedule.cpsat import _Model, ms
    from heron.schedule.ortools_cp import cp_model

    by_task = {e.task: e for e in best}
    running = {r.task for r in problem.running}
    tasks = [
        t if t.id in free or t.id in running or t.id not in by_task
        else t.replace(duration={by_task[t.id].agent: t.duration[by_task[t.id].agent]})
        for t in problem.tasks
    ]  # fmt: skip
    sub = problem.replace(tasks=tasks)
    model = _Model.build(sub, [], lb, cuts=False)
    if model is None or model.travel_relaxed:
        return None, False
    model.minimise_makespan()
    model.set_makespan_domain(model.makespan_low, ms(span_of(problem, best)))
    model.add_hints(best, complete=True)
    status, solver = model.run(seconds, 1, seed, clock, light=True)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return None, False
    return sequence_travel(problem, model.entries(solver)), status == cp_model.OPTIMAL
