"""List scheduling: fast, always feasible when any schedule is, never optimal by promise.

`greedy`: ready tasks by longest remaining chain first (topological order breaks
ties), each to the capable agent that finishes it earliest, counting travel.
`fifo`: the paper's "w/o MILP" ablation: the task that became ready first goes to
the capable agent that is free first.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from heron.dag import Dag
from heron.problem import Entry, Problem, Schedule
from heron.schedule.common import Clock, feasible, infeasibility_reason, infeasible, lower_bound, span_of


@dataclass
class GreedyScheduler:
    fifo: bool = False
    #: Bound the answer with the assignment LP too (False: the cheap bounds only; a loop
    #: that re-plans after every step needs the schedule, not a tighter bound on it).
    lp_bound: bool = True

    @property
    def name(self) -> str:
        return "fifo" if self.fifo else "greedy"

    def solve(self, problem: Problem, time_limit: float = 10.0, hint: Schedule | None = None) -> Schedule:  # noqa: ARG002
        t0 = time.perf_counter()
        reason = infeasibility_reason(problem)
        if reason:
            return infeasible(problem, self.name, reason)
        entries = greedy_entries(problem, fifo=self.fifo)
        left = time_limit - (time.perf_counter() - t0)  # the LP bound gets half of what is left
        bound = lower_bound(problem, lp=self.lp_bound and left > 0.01, lp_seconds=0.5 * left)
        return feasible(problem, entries, self.name, t0, bound=bound)


def greedy_entries(
    problem: Problem,
    fifo: bool = False,
    preference: dict[tuple[str, str], float] | None = None,
    slack: float = 0.0,
    factors: Mapping[str, float] | None = None,
) -> list[Entry]:
    """The list schedule itself (shared with CP-SAT, which uses it as a hint and fallback).

    `preference[(task, agent)]` in [0, 1] (e.g. the LP relaxation's assignment) makes an
    agent look `slack x duration x (1 - preference)` seconds later than it is, so work
    the relaxation gives to slower agents is not all grabbed by the fastest ones.
    `factors[task]` stretches the task's chain length (its priority), for
    `randomized_greedy`.
    """
    return to_entries(_list_schedule(problem, _Graph.of(problem), fifo, preference, slack, factors))


def to_entries(placed: list[Placed]) -> list[Entry]:
    """The Entry models of a list schedule's tuples (times rounded to ms)."""
    return [
        Entry(task=tid, agent=agent, start=round(start, 3), end=round(end, 3), travel=round(travel, 3))
        for tid, agent, start, end, travel in placed
    ]


@dataclass(frozen=True)
class _Graph:
    """What every list schedule of a problem shares: the open-task DAG as lists, the task
    order and the chain lengths (computed once for the many runs of `randomized_greedy`)."""

    order: dict[str, int]
    successors: dict[str, list[str]]
    predecessors: dict[str, list[str]]
    tail: dict[str, float]

    @classmethod
    def of(cls, problem: Problem) -> _Graph:
        g = problem.open_dag()
        return cls(
            order={t.id: i for i, t in enumerate(problem.open_tasks())},
            successors={t: list(g.successors(t)) for t in g},
            predecessors={t: list(g.predecessors(t)) for t in g},
            tail=_chain_tails(problem, g),
        )


Placed = tuple[str, str, float, float, float]  # task, agent, start, end, travel (unrounded)


def _list_schedule(
    problem: Problem,
    graph: _Graph,
    fifo: bool,
    preference: dict[tuple[str, str], float] | None,
    slack: float,
    factors: Mapping[str, float] | None,
) -> list[Placed]:
    """`greedy_entries`' schedule as tuples (building the Entry models is a third of a run)."""
    order, succ, pred = graph.order, graph.successors, graph.predecessors
    tail = graph.tail if factors is None else {t: v * factors.get(t, 1.0) for t, v in graph.tail.items()}
    free = {a: r for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None}
    where: dict[str, str | None] = dict.fromkeys(free)
    finish: dict[str, float] = {}
    resource_free: dict[str, float] = {}
    placed: list[Placed] = []
    released = {r.task for r in problem.running if r.released}

    def place(tid: str, agent: str, start: float, end: float, travel: float) -> None:
        task = problem.task(tid)
        placed.append((tid, agent, start, end, travel))
        finish[tid] = end
        if tid not in released:  # a process left running holds its agent no more
            free[agent] = max(free[agent], problem.released_at(tid, agent, start))
            where[agent] = task.end_location
        for r in task.resources:
            resource_free[r] = max(resource_free.get(r, 0.0), end)

    for run in problem.running:
        place(run.task, run.agent, problem.now, problem.now + run.remaining, 0.0)
    indegree = {t: len(ps) for t, ps in pred.items()}
    ready_at = {t: problem.now for t, d in indegree.items() if d == 0}
    for run in problem.running:
        ready_at.pop(run.task, None)
        for s in succ[run.task]:
            indegree[s] -= 1
            if indegree[s] == 0:  # every predecessor is running: the latest end
                ready_at[s] = max(finish[p] for p in pred[s])
    # Ready tasks in a heap: fifo by release time, greedy by longest chain (order breaks ties).
    heap = [((ready_at[t], order[t]) if fifo else (-tail[t], order[t]), t) for t in ready_at]
    heapq.heapify(heap)
    while heap:
        tid = heapq.heappop(heap)[1]
        task = problem.task(tid)
        earliest = max([ready_at.pop(tid), *(resource_free.get(r, 0.0) for r in task.resources)])
        weight = {a: slack * (1 - preference.get((tid, a), 0.0)) for a in task.duration} if preference else {}
        agent, start, travel = _pick_agent(problem, tid, free, where, earliest, fifo, weight)
        place(tid, agent, start, start + task.duration[agent], travel)
        for s in succ[tid]:
            indegree[s] -= 1
            if indegree[s] == 0:
                ready_at[s] = max(finish[p] for p in pred[s])
                heapq.heappush(heap, ((ready_at[s], order[s]) if fifo else (-tail[s], order[s]), s))
    return placed


def placed_span(problem: Problem, placed: list[Placed]) -> float:
    """The makespan of `placed` as its entries will have it (ends rounded to ms)."""
    return max([problem.now, *(round(p[3], 3) for p in placed)])


def _chain_tails(problem: Problem, g: Dag) -> dict[str, float]:
    """Per task: its shortest duration plus the longest such chain after it."""
    tail: dict[str, float] = {}
    for tid in reversed(g.topological_order()):
        own = min(problem.task(tid).duration.values(), default=0.0)
        tail[tid] = own + max((tail[s] for s in g.successors(tid)), default=0.0)
    return tail


def _pick_agent(
    problem: Problem,
    tid: str,
    free: dict[str, float],
    where: dict[str, str | None],
    earliest: float,
    fifo: bool,
    weight: dict[str, float],
) -> tuple[str, float, float]:
    """(agent, start, travel): fifo the agent free first, else the one finishing first
    (plus `weight[agent]` x duration of make-believe delay)."""
    task = problem.task(tid)
    best: tuple[float, float, float, str, float] | None = None
    for agent, dur in task.duration.items():
        if agent not in free:
            continue
        travel = problem.travel_time(agent, where[agent], task.start_location)
        start = max(free[agent] + travel, earliest)
        penalty = weight.get(agent, 0.0) * dur
        key = (free[agent], start, start + dur) if fifo else (start + dur + penalty, start, free[agent])
        if best is None or key < best[:3]:
            best = (*key, agent, travel)
    assert best is not None  # infeasibility_reason rules out tasks nobody can do
    return best[3], max(free[best[3]] + best[4], earliest), best[4]


def best_greedy(
    problem: Problem, preference: dict[tuple[str, str], float] | None, clock: Clock | None = None
) -> list[Entry]:
    """The shortest of the plain and the preference-guided list schedules (a few slacks),
    as many of those as `clock` leaves time for (the plain one always)."""
    t0 = time.perf_counter()
    candidates = [greedy_entries(problem)]
    one = time.perf_counter() - t0  # what one more run will take, about
    for k in (0.25, 0.5, 1.0, 2.0) if preference else ():
        if clock is not None and clock.left() <= 1.5 * one:
            break
        candidates.append(greedy_entries(problem, preference=preference, slack=k))
    return min(candidates, key=lambda es: span_of(problem, es))


#: Randomized list schedules: the chain-length noise of the first ones; then the share
#: of tasks whose priority each step of the climb changes, and by how much (log-normal).
NOISE = 0.2
CLIMB_SHARE = 0.03
CLIMB_SIGMA = 0.3
#: The climb stops once it has gone max(PATIENCE, runs until its last gain) runs without a
#: shorter schedule (50 x 10: its last gain at run 32 of 400; 100 x 10 still gains at 250).
PATIENCE = 50
#: A climb that has not gained for this many runs starts again from new random priorities.
RESTART = 60
ROUND_SLACKS = (0.0, 0.25, 0.5, 1.0)


def randomized_greedy(
    problem: Problem,
    preference: dict[tuple[str, str], float] | None,
    seed: int,
    clock: Clock | None = None,
    runs: int | None = None,
) -> list[Entry]:
    """The shortest list schedule found by perturbing priorities (chain lengths x factors).

    First one run per slack of ROUND_SLACKS (only 0 without `preference`), factors
    uniform in [1, 1 + NOISE); then a climb from the best: change the factors of a share
    CLIMB_SHARE of the tasks, keep the change if the makespan does not grow; a climb
    stuck for RESTART runs starts again from new random factors. Runs while `clock`
    leaves time for another, or `runs` of them (deterministic), and while the best still
    improves (PATIENCE), so that CP-SAT gets the time where it can prove the optimum.
    At 10 agents this beats the assignment search, which moves one task at a time (100
    tasks: 246 -> 231-246 by seed in 1 s at load 4-8, 2026).
    """
    rng = np.random.default_rng(seed)
    ids = [t.id for t in problem.open_tasks()]
    budget = runs if runs is not None else (None if clock is not None else 1)
    done, t0 = 0, time.perf_counter()

    def more() -> bool:
        if budget is not None:
            return done < budget
        return not done or clock is None or clock.left() > 1.5 * (time.perf_counter() - t0) / done

    graph = _Graph.of(problem)
    slacks = ROUND_SLACKS if preference else (0.0,)

    def start(slack: float) -> tuple[float, dict[str, float], float, list[Placed]]:
        factors = dict(zip(ids, (1.0 + NOISE * rng.random(len(ids))).tolist(), strict=True))
        placed = _list_schedule(problem, graph, False, preference, slack, factors)
        return placed_span(problem, placed), factors, slack, placed

    starts = [start(slack) for slack in slacks[: max(1, budget or len(slacks))]]
    done = len(starts)
    here = best = min(starts, key=lambda s: s[0])
    changed = max(1, round(CLIMB_SHARE * len(ids)))
    gained = moved = done  # runs at the last new best, and at the last gain of this climb
    while more() and done - gained <= max(PATIENCE, gained):
        if done - moved > RESTART:  # this climb is stuck: a new start
            here, moved = start(slacks[int(rng.integers(len(slacks)))]), done + 1
            done += 1
            continue
        span, factors, slack, _ = here
        trial = dict(factors)
        picks = rng.choice(len(ids), size=min(changed, len(ids)), replace=False)
        for j, z in zip(picks.tolist(), rng.standard_normal(len(picks)).tolist(), strict=True):
            trial[ids[j]] *= math.exp(CLIMB_SIGMA * z)
        placed = _list_schedule(problem, graph, False, preference, slack, trial)
        done += 1
        if placed_span(problem, placed) <= span:
            moved = done if placed_span(problem, placed) < span else moved
            here = (placed_span(problem, placed), trial, slack, placed)
        if here[0] < best[0]:
            best, gained = here, done
    return to_entries(best[3])
