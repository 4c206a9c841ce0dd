"""Large-neighbourhood search: re-solve part of a schedule with CP-SAT, keep the rest's agents.

Each step frees a neighbourhood of the incumbent (a window of consecutive tasks by start,
the tasks of a few agents with the last-finishing one first, or a random set) and fixes
every other task to its incumbent agent. The CP-SAT model of the whole problem is built
once (without the load cuts and the symmetry rows between identical agents, which fixed
agents make useless or contradictory); a step fixes the other tasks' assignment literals
by editing their domains in the model, so every schedule a step finds is a schedule of
the original problem. CP-SAT re-solves it for the makespan (all start times free,
hinted with the incumbent, which is a solution of it) within a deterministic limit: a
seed and a number of steps give one schedule however loaded the machine, as long as no
step reaches its wall cap. A step no worse is kept (plateau moves); the neighbourhood
grows after a step proven optimal and shrinks after one cut by its limit. Random choices
come from a seeded `numpy.random.Generator`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from heron.problem import Entry, Problem
from heron.schedule.common import Clock, sequence_travel, span_of

#: A step's CP-SAT deterministic limit and wall cap (s), the neighbourhood's first size
#: as a share of the movable tasks, its least size, and its growth/shrink factors.
STEP_DET, STEP_WALL = 0.02, 0.5
FIRST_SHARE, MIN_SIZE = 0.2, 4
GROW, SHRINK = 1.15, 0.8
#: Seconds a step needs at least (fixing the literals and CP-SAT's load of the model).
MIN_STEP_LEFT = 0.02


def improve(
    problem: Problem,
    entries: list[Entry],
    lb: float,
    clock: Clock,
    seconds: float,
    seed: int,
    steps: int | None = None,
) -> list[Entry]:
    """The best schedule found from `entries` within `seconds` of `clock` (and within
    `steps` steps: with those and time enough, the same seed gives the same schedule)."""
    running = {r.task for r in problem.running}
    movable = [t.id for t in problem.open_tasks() if t.id not in running and len(t.duration) > 1]
    stop = clock.elapsed() + seconds
    if len(movable) < 2 or seconds < MIN_STEP_LEFT:
        return entries
    model = _StepModel.of(problem, lb, clock, seconds)
    if model is None:
        return entries
    rng = np.random.default_rng(seed)
    best, span = entries, span_of(problem, entries)
    size = max(MIN_SIZE, round(FIRST_SHARE * len(movable)))
    step = 0
    while stop - clock.elapsed() > MIN_STEP_LEFT and model.above(span) and (steps is None or step < steps):
        free = neighbourhood(best, movable, min(size, len(movable)), rng, step)
        found, proven = model.step(best, free, min(STEP_WALL, stop - clock.elapsed()), seed + step)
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


class _StepModel:
    """The CP-SAT model of the whole problem (no load cuts, no symmetry rows: with most
    agents fixed they only cost), re-solved per step with other domains."""

    def __init__(self, problem: Problem, model: Any) -> None:
        from heron.schedule.ortools_cp import cp_model

        self.problem, self.model = problem, model
        proto = model.model.proto
        # The assignment variables to fix: one per option of a task with three or more,
        # the first agent's of a task with two (the other's literal is its negation); a
        # task with one agent has a constant.
        self.domains = [
            (tid, agent, proto.variables[lit.index].domain)
            for tid in model.task_ids
            if tid not in model.running and len(model.options[tid]) > 1
            for agent, lit in model.options[tid].items()
            if isinstance(lit, cp_model.IntVar)
        ]

    @classmethod
    def of(cls, problem: Problem, lb: float, clock: Clock, seconds: float) -> _StepModel | None:
        """The model, or None if building it takes more than `seconds` of `clock` or the
        LNS cannot help (travel left out of the model)."""
        from heron.schedule.cpsat import _Model  # cpsat imports this module on use

        class _Unbroken(_Model):
            def _break_symmetry(self) -> None:
                self.twins: list[list[str]] = []

        model = _Unbroken.build(problem, [], lb, clock, clock.left() - seconds, cuts=False)
        if model is None or model.travel_relaxed:
            return None
        model.minimise_makespan()
        return cls(problem, model)

    def above(self, span: float) -> bool:
        """Whether `span` may still be improved (it is above the model's least makespan)."""
        from heron.schedule.cpsat import ms

        return bool(ms(span) > self.model.makespan_low + 1)

    def step(
        self, best: list[Entry], free: set[str], wall: float, seed: int
    ) -> tuple[list[Entry] | None, bool]:
        """CP-SAT with every task outside `free` on its agent in `best`: (its schedule if it
        found one no longer than `best`, whether it proved that optimal)."""
        from heron.schedule.cpsat import ms
        from heron.schedule.ortools_cp import cp_model

        agent_of = {e.task: e.agent for e in best}
        for tid, agent, domain in self.domains:
            if tid in free or tid not in agent_of:
                domain[0], domain[1] = 0, 1
            else:
                domain[0] = domain[1] = int(agent == agent_of[tid])
        m = self.model
        m.set_makespan_domain(m.makespan_low, ms(span_of(self.problem, best)))
        m.add_hints(best, complete=True)
        # the model's own light, deterministic run: STEP_DET of CP-SAT's time, `wall` at most
        status, solver = m.run(STEP_DET, 1, seed, Clock(wall), light=True, deterministic=True)
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            return None, False
        return sequence_travel(self.problem, m.entries(solver)), status == cp_model.OPTIMAL
