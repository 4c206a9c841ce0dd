"""Assignment search for large problems: who does what, found by local search.

CP-SAT proves small problems optimal in milliseconds, but with hundreds of tasks and
several agents its own search barely moves from the hint in a few seconds. What
decides the makespan there is the assignment; the order then follows well from a
list rule. So: start from several LP assignments (the plain assignment LP, and ones
that keep each agent's load even over time), sequence each with a non-delay dispatch,
then move single tasks to other agents, mostly off the agent that finishes last,
keeping a move when the makespan does not grow. The best schedule is CP-SAT's hint.
"""

from __future__ import annotations

import heapq
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass

import networkx as nx
import numpy as np

from heron.problem import Entry, Problem
from heron.schedule.common import assignment_lp
from heron.schedule.greedy import Placed, placed_span, to_entries

#: LP variants whose rounded assignments seed the search: (phases, prefix order).
STARTS: tuple[tuple[int, str], ...] = ((1, "head"), (5, "head"), (10, "head"), (10, "tail"), (20, "tail"))
#: Share of moves that take a task off the agent finishing last (the rest: any task).
LATE_SHARE = 0.7


def dispatch(problem: Problem, agent_of: dict[str, str]) -> list[Entry]:
    """The non-delay schedule of a fixed assignment.

    Whenever an agent can start one of its tasks whose predecessors are done, it
    starts the one with the longest chain after it (assigned durations). Travel from
    the agent's previous task, resources, ready times and running tasks are respected.
    """
    return to_entries(_dispatch(problem, _Dag.of(problem, agent_of), agent_of))


@dataclass(frozen=True)
class _Dag:
    """The dependencies among a set of tasks, as lists (built once per search)."""

    successors: dict[str, list[str]]
    indegree: dict[str, int]
    order: list[str]  # topological

    @classmethod
    def of(cls, problem: Problem, tasks: Iterable[str]) -> _Dag:
        g = nx.DiGraph()
        g.add_nodes_from(tasks)
        g.add_edges_from(problem.open_deps())
        return cls(
            {t: list(g.successors(t)) for t in g},
            {t: g.in_degree(t) for t in g},
            list(nx.topological_sort(g)),
        )


def _dispatch(problem: Problem, dag: _Dag, agent_of: dict[str, str]) -> list[Placed]:
    """`dispatch` as tuples (building the Entry models was a third of a move)."""
    running = {r.task: r for r in problem.running}
    tail = _assigned_tails(problem, dag, agent_of)
    free = {a: r for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None}
    where: dict[str, str | None] = dict.fromkeys(free)
    resource_free, release = dict[str, float](), dict[str, float]()  # free from / released at
    indegree = dict(dag.indegree)
    events: list[tuple[float, str]] = []  # (end, task) of started tasks
    entries: list[Placed] = []

    def start(tid: str, agent: str, begin: float, length: float, travel: float) -> None:
        task = problem.task(tid)
        end = begin + length
        entries.append((tid, agent, begin, end, travel))
        free[agent], where[agent] = max(free[agent], end), task.end_location
        for r in task.resources:
            resource_free[r] = max(resource_free.get(r, 0.0), end)
        heapq.heappush(events, (end, tid))

    for run in problem.running:
        start(run.task, run.agent, problem.now, run.remaining, 0.0)
    waiting = _Waiting(free, release, tail)
    for t, d in indegree.items():
        if d == 0 and t not in running:
            release[t] = problem.now
            waiting.add(agent_of[t], t)
    while events or waiting.count:
        best: tuple[float, float, str, str, float] | None = None  # (start, -tail, task, agent, travel)
        for agent in waiting.agents():
            tid = waiting.peek(agent)
            task = problem.task(tid)
            travel = problem.travel_time(agent, where[agent], task.start_location)
            begin = max(
                [free[agent] + travel, release[tid], *(resource_free.get(r, 0.0) for r in task.resources)]
            )
            if best is None or (begin, -tail[tid]) < best[:2]:
                best = (begin, -tail[tid], tid, agent, travel)
        if best is None or (events and events[0][0] <= best[0]):
            end, done = heapq.heappop(events)
            for s in dag.successors[done]:
                indegree[s] -= 1
                if indegree[s] == 0:
                    release[s] = end
                    waiting.add(agent_of[s], s)
            continue
        begin, _, tid, agent, travel = best
        waiting.pop(agent)
        start(tid, agent, begin, problem.task(tid).duration[agent], travel)
    return entries


def _assigned_tails(problem: Problem, dag: _Dag, agent_of: dict[str, str]) -> dict[str, float]:
    """Per task: its assigned duration plus the longest such chain after it."""
    running = {r.task: r for r in problem.running}
    tail: dict[str, float] = {}
    for t in reversed(dag.order):
        own = running[t].remaining if t in running else problem.task(t).duration[agent_of[t]]
        tail[t] = own + max((tail[s] for s in dag.successors[t]), default=0.0)
    return tail


class _Waiting:
    """Per agent, its released tasks: which one it would start next, in O(log n).

    Tasks are released in time order (at the end of their last predecessor, and events
    end in time order), so each agent's queue is sorted by release. The agent's next task
    is the one with the longest chain among those released by the time it opens
    (max(free, earliest release)); that time never decreases, so a released task stays
    eligible and can wait in a heap by chain length (first released wins ties).
    """

    def __init__(self, free: dict[str, float], release: dict[str, float], tail: dict[str, float]) -> None:
        self.free, self.release, self.tail = free, release, tail
        self.queue: dict[str, deque[str]] = {a: deque() for a in free}
        self.eligible: dict[str, list[tuple[float, int, str]]] = {a: [] for a in free}
        self.opens: dict[str, float] = dict.fromkeys(free, float("-inf"))
        self.count, self.seq = 0, 0

    def add(self, agent: str, tid: str) -> None:
        self.queue[agent].append(tid)
        self.count += 1

    def agents(self) -> list[str]:
        return [a for a in self.queue if self.queue[a] or self.eligible[a]]

    def peek(self, agent: str) -> str:
        queue, heap = self.queue[agent], self.eligible[agent]
        first = self.release[queue[0]] if queue else float("inf")
        opens = max(self.free[agent], self.opens[agent] if heap else first)
        self.opens[agent] = opens
        while queue and self.release[queue[0]] <= opens:
            tid = queue.popleft()
            heapq.heappush(heap, (-self.tail[tid], self.seq, tid))
            self.seq += 1
        return heap[0][2]

    def pop(self, agent: str) -> str:
        self.count -= 1
        return heapq.heappop(self.eligible[agent])[2]


def _best_start(
    problem: Problem,
    dag: _Dag,
    options: dict[str, list[str]],
    seconds: float | None,
    t0: float,
    preference: dict[tuple[str, str], float] | None,
    lp_cost: float,
) -> tuple[float, dict[str, str], list[Placed]]:
    """The shortest dispatch of the rounded LP assignments of STARTS, as many as fit."""
    best: tuple[float, dict[str, str], list[Placed]] | None = None
    one = 0.0  # how long the last start took: another starts only if it fits
    for k, (phases, by) in enumerate(STARTS):
        began = time.perf_counter()
        left = None if seconds is None else seconds - (began - t0)
        if k > 0 and left is not None and left <= 1.5 * (one + (lp_cost if k == 1 else 0.0)):
            break
        if phases == 1 and preference is not None:
            x = preference
        else:
            x = assignment_lp(problem, phases=phases, by=by, seconds=left)[1]  # type: ignore[arg-type]
        agent_of = {t: max(opts, key=lambda a, t=t: x.get((t, a), 0.0)) for t, opts in options.items()}  # type: ignore[misc]
        entries = _dispatch(problem, dag, agent_of)
        if best is None or placed_span(problem, entries) < best[0]:
            best = (placed_span(problem, entries), agent_of, entries)
        one = time.perf_counter() - began
    assert best is not None
    return best


def search_assignment(
    problem: Problem,
    seconds: float | None,
    moves: int,
    seed: int = 0,
    preference: dict[tuple[str, str], float] | None = None,
    lp_cost: float = 0.0,
) -> list[Entry]:
    """The best schedule found from the LP starts by single-task moves.

    Stops after `moves` tried moves or `seconds` of wall clock (None: moves only, so
    the same problem and seed always give the same schedule). `preference` is the
    plain assignment LP's answer when the caller has it already, `lp_cost` the seconds
    it took (another start, an LP of its own, begins only if it fits).
    """
    t0 = time.perf_counter()
    running = {r.task: r.agent for r in problem.running}
    usable = {a for a in problem.agent_ids() if problem.ready_time(a) is not None}
    options = {
        t.id: [running[t.id]] if t.id in running else [a for a in t.duration if a in usable]
        for t in problem.open_tasks()
    }
    dag = _Dag.of(problem, options)
    span, agent_of, entries = _best_start(problem, dag, options, seconds, t0, preference, lp_cost)
    movable = [t for t, opts in options.items() if len(opts) > 1]
    rng = np.random.default_rng(seed)
    last = 0.0  # how long the last move took: another is tried only if it fits
    for _ in range(moves if movable else 0):
        began = time.perf_counter()
        if seconds is not None and began - t0 + last > seconds:
            break
        if rng.random() < LATE_SHARE:
            finish: dict[str, float] = {}
            for _, agent, _, end, _ in entries:
                finish[agent] = max(finish.get(agent, 0.0), round(end, 3))
            late = max(finish, key=finish.__getitem__)
            pool = [t for t in movable if agent_of[t] == late] or movable
        else:
            pool = movable
        tid = pool[int(rng.integers(len(pool)))]
        others = [a for a in options[tid] if a != agent_of[tid]]
        candidate = {**agent_of, tid: others[int(rng.integers(len(others)))]}
        tried = _dispatch(problem, dag, candidate)
        last = time.perf_counter() - began
        tried_span = placed_span(problem, tried)
        if tried_span <= span:
            span, agent_of, entries = tried_span, candidate, tried
    return to_entries(entries)
