"""Critical-path tabu search: who does what and in which order, judged by the longest path.

A schedule here is an agent per task and an order per agent; its makespan is the longest
path through the dependencies and each agent's order (every task as early as they allow).
Each iteration takes the tasks on a longest path, and for each the cheapest place to put
it (any capable agent, any position its dependencies allow), and makes the best move that
is not tabu: a task moved off an agent may not go back to it for a few iterations, unless
that gives a new best. The length of the longest path through the moved task is exact in
O(its dependencies) once the graph without it has been timed, so one iteration costs a few
passes over the graph per task on the path (the flexible job shop's classic search, after
Mastrolilli and Gambardella 2000). Random choices (ties, tenures) come from a seeded
`numpy.random.Generator`, so a seed and a number of iterations give one schedule.

It covers what the longest path can time: dependencies, agents' ready times, running and
done tasks, unattended parts (the agent is free early, successors wait for the end) and
capabilities. Travel and shared resources make the start of a task depend on more than
its two predecessors, so `applies` says no and the caller keeps its other searches.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from heron.problem import Entry, Problem
from heron.schedule.common import Clock

#: Tabu tenure: a task moved off an agent stays off it for U[TENURE_LOW, TENURE_HIGH)
#: iterations. After STALL iterations without a new best the search goes back to the best.
TENURE_LOW, TENURE_HIGH = 12, 25
STALL = 300
EPS = 1e-9


def applies(problem: Problem) -> bool:
    """Whether the longest path times every schedule of `problem` (no travel, no resources)."""
    no_travel = not any(problem.has_travel(a) for a in problem.agent_ids())
    return no_travel and not any(t.resources for t in problem.open_tasks())


@dataclass
class _Instance:
    """The open tasks as integers: durations, agent occupancies, dependencies, fixed tasks."""

    ids: list[str]
    agents: list[str]
    ready: list[float]
    dur: list[dict[int, float]]  # per task: capable usable agent -> duration
    occ: list[dict[int, float]]  # per task: agent -> seconds the agent is busy with it
    preds: list[list[int]]
    succs: list[list[int]]
    fixed: list[bool]  # running: at `now` on its agent, never moved
    on_agent: list[bool]  # False: a released running task (it holds no agent)
    rank: list[int]  # place in a topological order of the dependencies
    now: float

    @classmethod
    def of(cls, problem: Problem) -> _Instance:
        ids = [t.id for t in problem.open_tasks()]
        index = {t: i for i, t in enumerate(ids)}
        agents = problem.agent_ids()
        slot = {a: k for k, a in enumerate(agents)}
        ready = [math.inf if (r := problem.ready_time(a)) is None else r for a in agents]
        running = {r.task: r for r in problem.running}
        dur: list[dict[int, float]] = []
        occ: list[dict[int, float]] = []
        for tid in ids:
            task = problem.task(tid)
            if tid in running:
                run = running[tid]
                k = slot[run.agent]
                dur.append({k: run.remaining})
                occ.append({k: problem.released_at(tid, run.agent, problem.now) - problem.now})
            else:
                usable = {slot[a]: d for a, d in task.duration.items() if ready[slot[a]] < math.inf}
                dur.append(usable)
                occ.append({k: task.attended(agents[k]) for k in usable})
        preds: list[list[int]] = [[] for _ in ids]
        succs: list[list[int]] = [[] for _ in ids]
        for a, b in problem.open_deps():
            preds[index[b]].append(index[a])
            succs[index[a]].append(index[b])
        fixed = [tid in running for tid in ids]
        on_agent = [tid not in running or not running[tid].released for tid in ids]
        rank = [0] * len(ids)
        for i, tid in enumerate(problem.open_dag().topological_order()):
            rank[index[tid]] = i
        return cls(ids, agents, ready, dur, occ, preds, succs, fixed, on_agent, rank, problem.now)


class _State:
    """An assignment and per-agent orders, timed: heads (start), ends, agent-free times,
    tails (start to the end of the longest path after), a topological order."""

    def __init__(self, inst: _Instance, agent: list[int], seq: list[list[int]]) -> None:
        self.inst, self.agent, self.seq = inst, agent, seq
        n = len(inst.ids)
        # per task, on its agent: the duration, the agent's busy time and its ready time
        self.dur = [inst.dur[u][k] for u, k in enumerate(agent)]
        self.occ = [inst.occ[u][k] for u, k in enumerate(agent)]
        self.ready = [inst.ready[k] for k in agent]
        self.mpred, self.msucc = [-1] * n, [-1] * n
        for s in seq:
            for a, b in itertools.pairwise(s):
                self.msucc[a], self.mpred[b] = b, a
        self.order = self._topological()
        self.pos = [0] * n
        for i, u in enumerate(self.order):
            self.pos[u] = i
        self.start, self.end, self.free = self._forward(-1)
        self.tail = self._backward(-1)
        self.span = max([inst.now, *self.end])

    def _topological(self) -> list[int]:
        inst = self.inst
        indeg = [len(p) + (m >= 0) for p, m in zip(inst.preds, self.mpred, strict=True)]
        stack = [v for v, d in enumerate(indeg) if d == 0]
        order: list[int] = []
        while stack:
            u = stack.pop()
            order.append(u)
            nxt = [*inst.succs[u], self.msucc[u]] if self.msucc[u] >= 0 else inst.succs[u]
            for w in nxt:
                indeg[w] -= 1
                if indeg[w] == 0:
                    stack.append(w)
        assert len(order) == len(indeg), "an agent's order contradicts the dependencies"
        return order

    def _forward(self, skip: int) -> tuple[list[float], list[float], list[float]]:
        """Heads, ends and free times of every task with `skip` taken out (-1: none)."""
        inst, mpred, ready, preds, fixed = self.inst, self.mpred, self.ready, self.inst.preds, self.inst.fixed
        dur, occ, now = self.dur, self.occ, inst.now
        if skip < 0:
            n = len(inst.ids)
            start, end, free = [0.0] * n, [0.0] * n, [0.0] * n
            later, around = self.order, -1
        else:  # the tasks before `skip` in the order keep their times
            start, end, free = list(self.start), list(self.end), list(self.free)
            later, around = self.order[self.pos[skip] + 1 :], mpred[skip]
            end[skip] = -math.inf  # no successor waits for it
        for u in later:
            if fixed[u]:
                at = now
            else:
                m = mpred[u]
                if m == skip:
                    m = around
                at = ready[u]
                if m >= 0 and free[m] > at:
                    at = free[m]
                for p in preds[u]:
                    if end[p] > at:
                        at = end[p]
            start[u] = at
            end[u] = at + dur[u]
            free[u] = at + occ[u]
        return start, end, free

    def _backward(self, skip: int) -> list[float]:
        """Per task: from its start to the end of the longest path after it (`skip` out)."""
        inst, msucc, succs, on_agent, dur, occ = (
            self.inst,
            self.msucc,
            self.inst.succs,
            self.inst.on_agent,
            self.dur,
            self.occ,
        )
        if skip < 0:
            tail, earlier, around = [0.0] * len(inst.ids), self.order[::-1], -1
        else:  # the tasks after `skip` in the order keep their tails
            tail, earlier, around = list(self.tail), self.order[: self.pos[skip]][::-1], msucc[skip]
            tail[skip] = -math.inf  # no predecessor continues through it
        for u in earlier:
            d = best = dur[u]
            m = msucc[u]
            if m == skip:
                m = around
            if m >= 0 and on_agent[u] and occ[u] + tail[m] > best:
                best = occ[u] + tail[m]
            for w in succs[u]:
                if d + tail[w] > best:
                    best = d + tail[w]
            tail[u] = best
        return tail

    def critical(self) -> list[int]:
        """The movable tasks on a longest path (start + tail = makespan)."""
        inst = self.inst
        return [
            u
            for u in range(len(inst.ids))
            if not inst.fixed[u] and self.start[u] + self.tail[u] >= self.span - EPS
        ]

    def moves(self, v: int) -> list[tuple[float, float, int, int]]:
        """The best new place for `v` on each capable agent (tabu is per task and agent):
        (makespan after the move, or an upper bound on it; the longest path through v
        there; agent; position in that agent's order without v)."""
        inst = self.inst
        _, end, free = self._forward(v)
        tail = self._backward(v)
        end[v] = inst.now
        rest = max(end)  # the longest path that avoids v
        before = self._marked(v, backward=True)
        after = self._marked(v, backward=False)
        dag_head = max([inst.now, *(end[p] for p in inst.preds[v])])
        dag_tail = max([0.0, *(tail[w] for w in inst.succs[v])])
        own = self.agent[v]
        out: list[tuple[float, float, int, int]] = []
        for k, d in inst.dur[v].items():
            s = self.seq[k]
            here = s.index(v) if k == own else -1
            if here >= 0:
                s = s[:here] + s[here + 1 :]
            lo, hi = _window(s, before, after, inst.fixed)
            a, ready, alone = inst.occ[v][k], inst.ready[k], d + dag_tail
            best, at = math.inf, -1
            for i in range(lo, hi + 1):
                if i == here:
                    continue
                head = ready if i == 0 or free[s[i - 1]] < ready else free[s[i - 1]]
                if dag_head > head:
                    head = dag_head
                if head + alone >= best:  # heads only grow along the order
                    break
                through = alone if i == len(s) or a + tail[s[i]] < alone else a + tail[s[i]]
                if head + through < best:
                    best, at = head + through, i
            if at >= 0:
                out.append((best if best > rest else rest, best, k, at))
        return out

    def _marked(self, v: int, backward: bool) -> list[bool]:
        """Tasks that reach `v` (backward) or that `v` reaches, with v out of its order."""
        inst = self.inst
        mark = [False] * len(inst.ids)
        if backward:
            links, machine, order = inst.preds, self.mpred, reversed(self.order)
        else:
            links, machine, order = inst.succs, self.msucc, iter(self.order)
        for w in links[v]:
            mark[w] = True
        for u in order:
            if not mark[u] or u == v:
                continue
            for w in links[u]:
                mark[w] = True
            m = machine[u]
            if m == v:
                m = machine[v]
            if m >= 0:
                mark[m] = True
        return mark

    def moved(self, v: int, k: int, i: int) -> _State:
        """The state with `v` at position `i` of agent `k`'s order (without v)."""
        agent = list(self.agent)
        seq = [[u for u in s if u != v] for s in self.seq]
        agent[v] = k
        seq[k].insert(i, v)
        return _State(self.inst, agent, seq)

    def entries(self) -> list[Entry]:
        inst = self.inst
        agents, start, end = inst.agents, self.start, self.end
        return [
            Entry(task=tid, agent=agents[self.agent[u]], start=round(start[u], 3), end=round(end[u], 3))
            for u, tid in enumerate(inst.ids)
        ]


def _window(s: list[int], before: list[bool], after: list[bool], fixed: list[bool]) -> tuple[int, int]:
    """The positions in the order `s` where a task may go: after every task that reaches
    it (`before`) and a running one, before every task it reaches (`after`)."""
    lo = 1 if s and fixed[s[0]] else 0
    for i, u in enumerate(s):
        if before[u]:
            lo = i + 1
        elif after[u]:
            return lo, i
    return lo, len(s)


def _state_of(inst: _Instance, entries: list[Entry]) -> _State:
    """The assignment and orders of `entries` (running tasks first on their agents; tasks
    at one time, such as a chain of instant ones, in the order of their dependencies)."""
    index = {t: i for i, t in enumerate(inst.ids)}
    slot = {a: k for k, a in enumerate(inst.agents)}
    agent = [0] * len(inst.ids)
    seq: list[list[int]] = [[] for _ in inst.agents]
    fixed, rank = inst.fixed, inst.rank
    for e in sorted(entries, key=lambda e: (not fixed[index[e.task]], e.start, e.end, rank[index[e.task]])):
        u = index[e.task]
        agent[u] = slot[e.agent]
        if inst.on_agent[u]:
            seq[agent[u]].append(u)
    return _State(inst, agent, seq)


def improve(
    problem: Problem,
    entries: list[Entry],
    lb: float,
    clock: Clock | None,
    seconds: float | None,
    seed: int,
    iterations: int | None = None,
) -> list[Entry]:
    """The shortest schedule the search finds from `entries` (a valid schedule of
    `problem`, which `applies`) within `seconds` of `clock` and `iterations`; stops at
    `lb`. With `iterations` and no clock, the same seed gives the same schedule."""
    state = best = _state_of(_Instance.of(problem), entries)
    stop = None if clock is None or seconds is None else clock.elapsed() + seconds
    rng = np.random.default_rng(seed)
    tabu: dict[tuple[int, int], int] = {}  # (task, agent) -> last iteration it is tabu
    it = since = 0
    one = 0.0  # seconds the last iteration took: another starts only if it fits
    while best.span > lb + EPS and (iterations is None or it < iterations):
        if clock is not None and stop is not None and clock.elapsed() + one > stop:
            break
        began = clock.elapsed() if clock is not None else 0.0
        move = _best_move(state, tabu, it, best.span, rng)
        if move is None:
            break
        v, k, i = move
        tabu[v, state.agent[v]] = it + int(rng.integers(TENURE_LOW, TENURE_HIGH))
        state = state.moved(v, k, i)
        it, since = it + 1, since + 1
        if state.span < best.span - EPS:
            best, since = state, 0
        elif since > STALL:  # back to the best
            state, since = best, 0
        if clock is not None:
            one = clock.elapsed() - began
    return best.entries()


def _best_move(
    state: _State, tabu: dict[tuple[int, int], int], it: int, best: float, rng: np.random.Generator
) -> tuple[int, int, int] | None:
    """(task, agent, position) of the best move of a task on a longest path that is not
    tabu or gives a makespan below `best`; ties by the path through the task, then at random."""
    chosen: tuple[float, float, float, int, int, int] | None = None
    for v in state.critical():
        for span, length, k, i in state.moves(v):
            if tabu.get((v, k), -1) >= it and span >= best - EPS:
                continue
            key = (span, length, float(rng.random()), v, k, i)
            if chosen is None or key < chosen:
                chosen = key
    return None if chosen is None else chosen[3:]
