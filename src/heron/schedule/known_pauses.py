"""CP-SAT for a plan made knowing when people will pause: the oracle's plans.

A simulated person pauses inside their k-th task (Algorithm 1 draws k and the pause's
length independently of the plan), so which task holds the pause depends on the plan
itself. This model lets the optimiser choose knowingly: each task a paused person may do
takes their pause longer exactly when it is their k-th task (k of their other new tasks
come before it on their circuit). The answer keeps that plan's assignment and per-agent
order and is re-timed on the problem's own durations (pauses are not part of a
`Problem`), so it validates like any schedule and executes in the order that makes the
pauses cost least. Reached as `cpsat` with the option `pauses`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from heron.errors import SolverError
from heron.problem import Entry, Problem, Schedule
from heron.schedule.common import Clock, infeasibility_reason, infeasible, lower_bound, retime, span_of
from heron.schedule.cpsat import SMALL_TASKS, CpSatScheduler, KnownPause, _Model
from heron.schedule.greedy import greedy_entries
from heron.schedule.ortools_cp import cp_model

#: How a schedule's `reason` begins when the plan is proven optimal with its known pauses.
PROVEN = "optimal for the known pauses"


def known_pauses(raw: Sequence[Any]) -> tuple[KnownPause, ...]:
    """`[agent, k, seconds]` triples (or KnownPause) as KnownPause; a bad one is a SolverError."""
    out = []
    for item in raw:
        if isinstance(item, KnownPause):
            out.append(item)
            continue
        try:
            agent, index, seconds = item
            pause = KnownPause(str(agent), int(index), float(seconds))
        except (TypeError, ValueError):
            raise SolverError(f"a known pause is [agent, k, seconds], not {item!r}") from None
        if pause.index < 0 or pause.seconds < 0:
            raise SolverError(f"known pause {item!r}: k and seconds must be >= 0")
        out.append(pause)
    return tuple(out)


def solve_with_pauses(
    cfg: CpSatScheduler, problem: Problem, time_limit: float, hint: Schedule | None
) -> Schedule:
    """Minimise the makespan with each person's pause on whichever task is their k-th."""
    pauses = tuple(p for p in known_pauses(cfg.pauses) if p.agent in problem.agent_ids())
    clock = Clock(cfg.guard * time_limit + 5.0 if cfg.deterministic else time_limit)
    if reason := infeasibility_reason(problem):
        return infeasible(problem, cfg.name, reason)
    start = _start(problem, cfg.start_from, hint)
    bound = lower_bound(problem, lp=False)
    model = _Model(problem, start, bound, pauses=pauses)
    scale = model.minimise_lexicographic(cfg.balance_weight, cfg.switch_weight)
    budget = time_limit if cfg.deterministic else max(0.01, clock.left() - 0.02)
    if len(model.task_ids) <= SMALL_TASKS:  # as CpSatScheduler's one weighted solve
        status, solver = model.run_escalating(budget, cfg.workers, cfg.seed, clock, cfg.deterministic)
    else:
        status, solver = model.run(
            budget, cfg.workers, cfg.seed, clock, light=True, deterministic=cfg.deterministic
        )
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        entries, label = retime(problem, start), "the starting plan (CP-SAT found none in time)"
    else:
        entries = retime(problem, model.entries(solver))
        found = int(solver.best_objective_bound) // scale / 1000
        label = PROVEN if status == cp_model.OPTIMAL else "best found for the known pauses"
        label += (
            f": makespan with the pauses {solver.value(model.makespan) / 1000:.3f} s (bound {found:.3f} s)"
        )
    makespan = span_of(problem, entries)
    return Schedule(
        status="FEASIBLE",
        makespan=makespan,
        lower_bound=round(min(bound, makespan), 3),
        solve_seconds=clock.elapsed(),
        solver=cfg.name,
        entries=tuple(entries),
        reason=f"{label}; times shown without the pauses",
    )


def _start(problem: Problem, start_from: Sequence[Any], hint: Schedule | None) -> list[Entry]:
    """The plan the search starts from: `start_from` ([task, agent, start] each, e.g. a
    realised run) if it covers the open tasks, else the hint, else a greedy schedule."""
    open_ids = {t.id for t in problem.open_tasks()}
    try:
        given = [Entry(task=str(t), agent=str(a), start=float(s), end=float(s)) for t, a, s in start_from]
    except (TypeError, ValueError):
        raise SolverError("start_from is a list of [task, agent, start seconds]") from None
    if given and {e.task for e in given} == open_ids:
        return retime(problem, given)
    return list(hint.entries) if hint is not None and hint.has_solution else greedy_entries(problem)
