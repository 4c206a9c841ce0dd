"""The stability objective of a re-plan: after the makespan, change little for the people.

A plan that keeps changing is a worse plan for a person even when it is a few seconds
shorter. Given the makespan M of the best schedule found, this re-solves the CP-SAT
model with the makespan capped at M + slack (`Problem.stability`: the smaller of a share
of the remaining time and a number of seconds) and minimises, lexicographically:

1. for each person, tasks moved to or from them (`MOVE_MS` each), tasks whose order
   changed among theirs (`ORDER_MS` a pair), a task put before their previous next task
   (`NEXT_MS`), and the shift of that next task's start (whole seconds, as ms);
2. then the usual balance and switches.

`plan_churn` measures the same three things between two schedules, per person.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from typing import TYPE_CHECKING, Any

from heron.dag import CycleError
from heron.model import Frozen
from heron.problem import Entry, PlannedTask, Problem, Schedule
from heron.schedule.ortools_cp import cp_model

if TYPE_CHECKING:
    from heron.schedule.common import Clock
    from heron.schedule.cpsat import _Model

MS = 1000
MOVE_MS = 30_000  # a task moved to or from a person weighs as 30 s of shift
ORDER_MS = 10_000
NEXT_MS = 10_000


class Churn(Frozen):
    """What one re-plan changed for one person."""

    agent: str
    moved: int  # tasks now on another agent (to or from this person)
    reordered: int  # pairs of this person's tasks whose order flipped
    next_changed: bool  # their next task is another one
    next_shift: float | None  # seconds their next task's start moved (None: no next task)

    @property
    def changes(self) -> int:
        return self.moved + self.reordered


def plan_churn(
    old: Schedule,
    new: Schedule,
    people: list[str],
    started: set[str],
    declined: dict[str, set[str]] | None = None,
) -> list[Churn]:
    """Per person: moves, flipped pairs and next-task shift from `old` to `new` (unstarted tasks).

    A task the person declined moving off them is what they asked for, not churn.
    """
    before = {e.task: e for e in old.entries if e.task not in started}
    after = {e.task: e for e in new.entries if e.task not in started}
    common = before.keys() & after.keys()
    out = []
    for p in people:
        asked = (declined or {}).get(p, set())
        moved = sum(1 for t in common if (before[t].agent == p) != (after[t].agent == p) and t not in asked)
        mine = [t for t in common if before[t].agent == p and after[t].agent == p]
        flipped = sum(
            1
            for a, b in itertools.combinations(mine, 2)
            if (before[a].start - before[b].start) * (after[a].start - after[b].start) < 0
        )
        old_next = _first(before.values(), p)
        new_next = _first(after.values(), p)
        shift = abs(new_next.start - old_next.start) if old_next and new_next else None
        changed = (old_next is None) != (new_next is None) or (
            old_next is not None and new_next is not None and old_next.task != new_next.task
        )
        out.append(Churn(agent=p, moved=moved, reordered=flipped, next_changed=changed, next_shift=shift))
    return out


def _first(entries: Iterable[Entry], agent: str) -> Entry | None:
    mine = [e for e in entries if e.agent == agent]
    return min(mine, key=lambda e: (e.start, e.task)) if mine else None


def makespan_cap(problem: Problem, makespan_ms: int) -> int:
    """The largest makespan (ms) the stability re-solve may use."""
    st = problem.stability
    assert st is not None
    remaining = max(0, makespan_ms - round(problem.now * MS))
    slack = min(st.tolerance * remaining, st.tolerance_seconds * MS)
    return makespan_ms + int(slack)


def stability_terms(model: _Model) -> list[Any]:
    """The weighted stability terms of the model's problem (ms)."""
    p, m = model.problem, model.model
    st = p.stability
    assert st is not None
    running = {r.task for r in p.running}
    prev = {e.task: e for e in st.previous if e.task in model.start and e.task not in running}
    people = [a for a in st.people if a in p.agent_ids()]
    terms: list[Any] = []
    for t, e in prev.items():
        for person in people:
            lit = model.x.get((t, person))
            if lit is None:
                continue
            moved = lit.negated() if e.agent == person else lit
            terms.append(MOVE_MS * moved)
    for person in people:
        mine = sorted((e for e in prev.values() if e.agent == person), key=lambda e: (e.start, e.task))
        if not mine:
            continue
        first = mine[0]
        terms += _next_terms(model, person, first)
        for a, b in itertools.combinations(mine, 2):
            xa, xb = model.x.get((a.task, person)), model.x.get((b.task, person))
            if xa is None or xb is None:
                continue
            flip = m.new_bool_var(f"flip[{person},{a.task},{b.task}]")
            m.add(model.start[a.task] <= model.start[b.task]).only_enforce_if([xa, xb, flip.negated()])
            terms.append(ORDER_MS * flip)
    return terms


def _next_terms(model: _Model, person: str, first: PlannedTask) -> list[Any]:
    """The shift of the person's previous next task, and any task put before it on them."""
    m, t = model.model, first.task
    shift = m.new_int_var(0, model.horizon // MS + 1, f"shift[{person}]")
    prev_ms = round(first.start * MS)
    m.add(MS * shift >= model.start[t] - prev_ms)
    m.add(MS * shift >= prev_ms - model.start[t])
    terms = [MS * shift]
    x_first = model.x.get((t, person))
    for other in model.task_ids:
        lit = model.x.get((other, person))
        if other == t or lit is None or x_first is None:
            continue
        ahead = m.new_bool_var(f"ahead[{person},{other}]")
        m.add(model.start[other] >= model.start[t]).only_enforce_if([lit, x_first, ahead.negated()])
        terms.append(NEXT_MS * ahead)
    return terms


def refine_for_stability(
    model: _Model,
    makespan_ms: int,
    best: list[Entry],
    weights: tuple[int, int],
    time_limit: float,
    workers: int,
    seed: int,
    clock: Clock,
    deterministic: bool,
    light: bool = False,
) -> list[Entry] | None:
    """Re-solve under the makespan cap: stability first, then balance, switches and makespan
    (whole seconds); `weights` are the balance and switch weights. None if nothing found."""
    m = model.model
    cap = makespan_cap(model.problem, makespan_ms)
    m.add(model.makespan <= cap)
    m.clear_hints()  # type: ignore[no-untyped-call]
    kept = previous_plan_now(model.problem, best)
    start = kept if kept is not None and max(round(e.end * MS) for e in kept) <= cap else best
    model._hint(start, check=False)  # noqa: SLF001 - the stability objective extends the CP-SAT model
    stable = stability_terms(model)
    secondary, worst = model._secondary(*weights)  # noqa: SLF001
    span_s = m.new_int_var(0, cap // MS + 1, "makespan_s")
    m.add(MS * span_s >= model.makespan)
    scale = worst + cap // MS + 2
    m.minimize(scale * sum(stable) + sum(secondary) + span_s)
    status, solver = model.run(time_limit, workers, seed, clock, light=light, deterministic=deterministic)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        return None
    return model.entries(solver)


def previous_plan_now(problem: Problem, best: list[Entry]) -> list[Entry] | None:
    """The previous plan kept: its agents and order for the tasks not started, re-timed to
    now (tasks it did not have, or whose agent can no longer do them, as in `best`).

    Within the makespan cap it changes nothing for anyone, so the stability solve starts
    from it (a hint); None if the mix of orders is not consistent.
    """
    from heron.schedule.common import retime

    st = problem.stability
    assert st is not None
    prev = {e.task: e for e in st.previous}
    running = {r.task for r in problem.running}
    mixed = []
    for e in best:
        p = prev.get(e.task)
        if e.task in running or p is None or p.agent not in problem.task(e.task).duration:
            mixed.append(e)
            continue
        seconds = problem.task(e.task).duration[p.agent]
        mixed.append(e.replace(agent=p.agent, start=p.start, end=p.start + seconds))
    try:
        return retime(problem, mixed)
    except CycleError:  # an order of the old plan against one of the new tasks
        return None
