"""What every scheduler shares: the infeasibility pre-check and the lower bound."""

from __future__ import annotations

import threading
import time
from typing import Any, Literal

from heron.dag import Dag
from heron.problem import Entry, Problem, Schedule, agent_sequences, dispatch_order


class Clock:
    """The deadline of one call: every phase asks how much is left."""

    def __init__(self, seconds: float) -> None:
        self.t0 = time.perf_counter()
        self.end = self.t0 + seconds

    def left(self) -> float:
        return self.end - time.perf_counter()

    def elapsed(self) -> float:
        return time.perf_counter() - self.t0


def finish_reserve(tasks: int) -> float:
    """Seconds kept for reading the answer out, adding travel and validating it (measured:
    about 25 us a task on 2 idle cores, 70 us at load 12, 2026), so the whole call ends by
    its deadline."""
    return 0.02 + 5e-5 * tasks


def infeasibility_reason(problem: Problem) -> str | None:
    """One line naming why no schedule can exist, or None when one may."""
    holder: dict[str, str] = {}
    for run in problem.running:
        for res in problem.task(run.task).resources:
            if res in holder:
                return (
                    f"running tasks {holder[res]!r} and {run.task!r} both hold resource {res!r}, "
                    "which takes one task at a time; mark one of them done or not started"
                )
            holder[res] = run.task
    for task in problem.open_tasks():
        if not task.duration:
            agents = ", ".join(problem.agent_ids())
            return f"task {task.id!r}: no agent can do it (no duration for any of: {agents})"
        able = [a for a in task.duration if problem.ready_time(a) is not None]
        if not able:
            who = ", ".join(repr(a) for a in task.duration)
            return f"task {task.id!r}: only {who} can do it, and never available"
    return None


def span_of(problem: Problem, entries: list[Entry]) -> float:
    """The makespan of a list of entries (the problem's `now` if there are none)."""
    return max([problem.now, *(e.end for e in entries)])


def feasible(
    problem: Problem,
    entries: list[Entry],
    solver: str,
    t0: float,
    reason: str | None = None,
    bound: float | None = None,
) -> Schedule:
    """A FEASIBLE schedule from a heuristic's entries, with the lower bound (`bound`, or
    computed here) and the time since `t0`."""
    makespan = span_of(problem, entries)
    if bound is None:
        bound = lower_bound(problem)
    return Schedule(
        status="FEASIBLE",
        makespan=round(makespan, 3),
        lower_bound=round(min(bound, makespan), 3),
        solve_seconds=time.perf_counter() - t0,
        solver=solver,
        entries=tuple(entries),
        reason=reason,
    )


def infeasible(problem: Problem, solver: str, reason: str, seconds: float = 0.0) -> Schedule:  # noqa: ARG001
    return Schedule(status="INFEASIBLE", solver=solver, reason=reason, solve_seconds=seconds)


def free_from(problem: Problem) -> dict[str, float]:
    """Per usable agent: the earliest start of a new task, max(ready time, end of its running task).

    An agent may finish its running task before it becomes available (a person who
    stops at 40 s and is back at 50 s): new work waits for both.
    """
    out = {a: r for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None}
    for run in problem.running:
        if run.agent in out:
            out[run.agent] = max(out[run.agent], problem.released_at(run.task, run.agent, problem.now))
    return out


def fastest_attended(problem: Problem, full: dict[str, float] | None = None) -> dict[str, float]:
    """Every open task's shortest time holding an agent (an unattended process frees it);
    `full`: `fastest_all(problem)` if already at hand."""
    full = fastest_all(problem) if full is None else full
    return {tid: max(0.0, w - problem.task(tid).unattended) for tid, w in full.items()}


def fastest_all(problem: Problem) -> dict[str, float]:
    """Every open task's shortest duration (a running task's remaining time)."""
    running = {r.task: r.remaining for r in problem.running}
    ready = {a: problem.ready_time(a) for a in problem.agent_ids()}
    return {
        t.id: running[t.id]
        if t.id in running
        else min(d for a, d in t.duration.items() if ready.get(a) is not None)
        for t in problem.open_tasks()
    }


def lower_bound(problem: Problem, lp: bool = True, lp_seconds: float | None = None) -> float:
    """The best of five bounds on the makespan.

    Critical path with each task's fastest capable agent; average load; head-body-tail
    per group of agents; the work on each unary resource (`resource_bound`); and the LP
    relaxation of the assignment (fractional tasks, the load of every agent that takes
    part, from when it is free, at most the makespan), which sees that human-only work
    piles up on humans. `lp_seconds` limits the LP (out of time it adds nothing).
    """
    tasks = problem.open_tasks()
    if not tasks:
        return problem.now
    ready = free_from(problem)
    work = fastest_all(problem)
    g = problem.open_dag()
    order = g.topological_order()
    running = {r.task for r in problem.running}
    finish: dict[str, float] = {}
    for tid in order:
        able = (ready[a] for a in problem.task(tid).duration if a in ready)
        base = problem.now if tid in running else min(able)
        start = max([base, *(finish[p] for p in g.predecessors(tid))])
        finish[tid] = start + work[tid]
    path = max(finish.values())
    attended = fastest_attended(problem, work)  # agents are held only for the attended part
    load = load_bound(problem, sum(w for t, w in attended.items() if t not in running), ready)
    tail: dict[str, float] = {}
    for tid in reversed(order):
        tail[tid] = max((work[s] + tail[s] for s in g.successors(tid)), default=0.0)
    head = {tid: finish[tid] - work[tid] for tid in finish}
    hbt = head_body_tail_bound(problem, head, tail, attended, set(ready))
    unary = resource_bound(problem, head, tail, work)
    lp_value = assignment_lp(problem, seconds=lp_seconds)[0] if lp else 0.0
    return max(path, load, hbt, unary, lp_value, problem.now)


def load_bound(problem: Problem, work: float, free: dict[str, float] | None = None) -> float:
    """`work` seconds shared by the agents that take part, each from when it is free.

    The agents that take part are unknown, but k of them cannot do better than the k
    free first: the makespan is at least min over k of max(o_k, (work + o_1..o_k) / k),
    with o the agents' free times in increasing order. (Counting every agent would let
    one that joins late, or never, raise the bound above the optimum.)
    """
    offsets = sorted((free_from(problem) if free is None else free).values())
    if work <= 0 or not offsets:
        return problem.now
    best, total = float("inf"), 0.0
    for k, o in enumerate(offsets, start=1):
        total += o
        best = min(best, max(o, (work + total) / k))
    return best


def head_body_tail_bound(
    problem: Problem,
    head: dict[str, float],
    tail: dict[str, float],
    work: dict[str, float],
    usable: set[str],
) -> float:
    """Tasks that only a group of m agents can do, all starting after h: h + work/m + min tail.

    Taken over the groups 'everyone', 'the humans', 'the robots' and every threshold h
    of the earliest start (and symmetrically of the tail): precedence and load together.
    """
    running = {r.task for r in problem.running}
    kinds = {a.id: a.kind for a in problem.agents}
    able = {t.id: {a for a in t.duration if a in usable} for t in problem.open_tasks() if t.id not in running}
    best = 0.0
    for kind in (None, "human", "robot"):
        group = {a for a in usable if kind is None or kinds[a] == kind}
        if not group:
            continue
        members = [t for t, who in able.items() if who <= group]
        if not members:
            continue
        for key, other in ((head, tail), (tail, head)):
            ordered = sorted(members, key=lambda t: key[t], reverse=True)
            total, least_other = 0.0, float("inf")
            size = len(group)
            for t in ordered:  # tasks whose head (tail) is at least key[t]
                total += work[t]
                if other[t] < least_other:
                    least_other = other[t]
                value = key[t] + total / size + least_other
                if value > best:
                    best = value
    return best


def resource_bound(
    problem: Problem, head: dict[str, float], tail: dict[str, float], work: dict[str, float]
) -> float:
    """A unary resource (the knife) holds its tasks one at a time, whoever does them:
    those starting after h take h + their work + the least tail among them (and
    symmetrically from the tails). Egg salad's four 25 s slices after the knife is fetched."""
    holders: dict[str, list[str]] = {}
    for task in problem.open_tasks():
        for res in task.resources:
            holders.setdefault(res, []).append(task.id)
    best = 0.0
    for members in holders.values():
        for key, other in ((head, tail), (tail, head)):
            total, least_other = 0.0, float("inf")
            for t in sorted(members, key=lambda t: key[t], reverse=True):
                total += work[t]
                least_other = min(least_other, other[t])
                best = max(best, key[t] + total + least_other)
    return best


class _LpLoader:
    """scipy's LP solver, imported once per process in a background thread.

    Importing scipy.optimize takes 0.5-2 s (2 cores, 2026), more than a short time
    limit: a call that needs the LP waits for the import only as long as its budget
    allows and goes without the LP otherwise (the import goes on for later calls).
    """

    def __init__(self) -> None:
        self.thread: threading.Thread | None = None
        self.linprog: Any = None
        self.error: BaseException | None = None
        self.lock = threading.Lock()

    def _load(self) -> None:
        try:
            from scipy.optimize import linprog

            self.linprog = linprog
        except BaseException as exc:  # re-raised in the caller's thread
            self.error = exc

    def get(self, seconds: float | None) -> Any:
        """`linprog`, or None if it is not importable within `seconds` (None: wait)."""
        if self.linprog is not None:
            return self.linprog
        with self.lock:
            if self.thread is None:
                self.thread = threading.Thread(target=self._load, name="heron-scipy-import", daemon=True)
                self.thread.start()
        self.thread.join(None if seconds is None else max(0.0, seconds))
        if self.error is not None:
            raise self.error
        return self.linprog


LP_LOADER = _LpLoader()


def assignment_lp(
    problem: Problem,
    phases: int = 1,
    by: Literal["head", "tail"] = "head",
    phase_weight: float = 0.1,
    seconds: float | None = None,
) -> tuple[float, dict[tuple[str, str], float]]:
    """The assignment LP's optimum and its fractional assignment x[(task, agent)].

    Every task not yet running is split over its capable agents; an agent that takes
    any share works from when it is free (`free_from`) for its load: o_a u_a + load_a <= C
    with u_a >= x[i, a] (an agent free only late need not take part). Running tasks end
    at their fixed times. With `phases` > 1 it also keeps every agent's load even over
    time: the tasks are cut into `phases` prefixes by earliest start (`by="head"`) or by
    longest remaining chain (`by="tail"`, longest first), and `phase_weight` x the
    largest load of each prefix is added to the objective. That assignment is a
    heuristic (the value is then no bound): the plain LP spreads the total load but may
    give one agent all the late work. `seconds` limits the call (the import of scipy, the
    matrices, HiGHS); out of time, the value is the running tasks' end (still a bound)
    and the assignment empty.
    """
    t0 = time.perf_counter()
    running = {r.task: r for r in problem.running}
    fixed_end = max([problem.now, *(problem.now + r.remaining for r in problem.running)])
    linprog = LP_LOADER.get(seconds)
    if linprog is None:
        return fixed_end, {}
    offset = free_from(problem)
    var = [
        (t.id, a, t.attended(a))  # an agent's load is the attended part of its tasks
        for t in problem.open_tasks()
        if t.id not in running
        for a in t.duration
        if a in offset
    ]
    if not var:
        return fixed_end, {(t, r.agent): 1.0 for t, r in running.items()}
    task_row = {t: i for i, t in enumerate(dict.fromkeys(t for t, _, _ in var))}
    prefixes = _lp_prefixes(problem, set(task_row), phases, by)
    lp = _lp_arrays(var, offset, task_row, prefixes, phase_weight)
    left = None if seconds is None else seconds - (time.perf_counter() - t0)
    if left is not None and left <= 0.001:
        return fixed_end, {}
    res = linprog(**lp, method="highs", options={} if left is None else {"time_limit": left})
    if res.status != 0:
        return fixed_end, {}
    x = {(t, a): float(v) for (t, a, _), v in zip(var, res.x[: len(var)], strict=True)}
    x.update({(t, r.agent): 1.0 for t, r in running.items()})
    return max(float(res.x[-1]), fixed_end), x


def _lp_prefixes(problem: Problem, tasks: set[str], phases: int, by: str) -> list[set[str]]:
    """The task sets whose loads the LP weighs: `phases` - 1 prefixes by earliest start
    (or by longest remaining chain), then all tasks (whose load is the makespan)."""
    if phases <= 1:
        return [tasks]
    import numpy as np

    head, tail = heads_and_tails(problem)
    score = head if by == "head" else {t: -v for t, v in tail.items()}
    cuts = np.quantile([score[t] for t in tasks], np.linspace(0, 1, phases + 1)[1:-1])
    return [{t for t in tasks if score[t] <= cut} for cut in cuts] + [tasks]


def _lp_arrays(
    var: list[tuple[str, str, float]],
    offset: dict[str, float],
    task_row: dict[str, int],
    prefixes: list[set[str]],
    phase_weight: float,
) -> dict[str, Any]:
    """linprog's arguments: columns x[i, a], then u_a, then one load per prefix (the last
    is the makespan C); one equality row per task (its shares sum to 1)."""
    import numpy as np
    from scipy.sparse import coo_matrix

    agents = list(offset)
    nu = len(agents)
    n = len(var) + nu + len(prefixes)
    rows, cols, vals, rhs = _lp_rows(var, agents, offset, prefixes)
    ub = coo_matrix((vals, (rows, cols)), shape=(len(rhs), n))
    eq = coo_matrix(
        ([1.0] * len(var), ([task_row[t] for t, _, _ in var], range(len(var)))), shape=(len(task_row), n)
    )
    c = np.zeros(n)
    c[len(var) + nu :] = phase_weight
    c[-1] = 1.0
    return {
        "c": c,
        "A_ub": ub.tocsr(),
        "b_ub": np.array(rhs),
        "A_eq": eq.tocsr(),
        "b_eq": np.ones(len(task_row)),
        "bounds": [(0, 1)] * (len(var) + nu) + [(0, None)] * len(prefixes),
    }


def _lp_rows(
    var: list[tuple[str, str, float]], agents: list[str], offset: dict[str, float], prefixes: list[set[str]]
) -> tuple[list[int], list[int], list[float], list[float]]:
    """The assignment LP's <= rows: x[i, a] - u_a <= 0, and per prefix and agent
    o_a u_a + load_a - C_k <= 0 (columns: x, then u, then the prefix loads C_k)."""
    col = {a: i for i, a in enumerate(agents)}
    nu = len(agents)
    rows: list[int] = []
    cols: list[int] = []
    vals: list[float] = []
    rhs: list[float] = []
    for j, (_, a, _) in enumerate(var):
        rows += [len(rhs), len(rhs)]
        cols += [j, len(var) + col[a]]
        vals += [1.0, -1.0]
        rhs.append(0.0)
    for k, members in enumerate(prefixes):
        first = len(rhs)
        for j, (t, a, d) in enumerate(var):
            if t in members:
                rows.append(first + col[a])
                cols.append(j)
                vals.append(d)
        for i, a in enumerate(agents):
            rows += [first + i, first + i]
            cols += [len(var) + i, len(var) + nu + k]
            vals += [offset[a], -1.0]
            rhs.append(0.0)
    return rows, cols, vals, rhs


def heads_and_tails(problem: Problem) -> tuple[dict[str, float], dict[str, float]]:
    """Per open task: the earliest start and the longest chain after it, fastest agents, no waits."""
    work = fastest_all(problem)
    g = problem.open_dag()
    order = g.topological_order()
    head: dict[str, float] = {}
    for t in order:
        head[t] = max((head[p] + work[p] for p in g.predecessors(t)), default=0.0)
    tail: dict[str, float] = {}
    for t in reversed(order):
        tail[t] = max((work[s] + tail[s] for s in g.successors(t)), default=0.0)
    return head, tail


def sequence_travel(problem: Problem, entries: list[Entry]) -> list[Entry]:
    """Fill each entry's `travel` from the agent's previous task (or its start pose), in
    an order the times allow (`agent_sequences`: tasks that start together may need one)."""
    out: list[Entry] = []
    running = {r.task for r in problem.running}
    released = {r.task for r in problem.running if r.released}  # processes hold no agent
    out += [e if e.travel == 0 else e.replace(travel=0.0) for e in entries if e.task in released]
    for agent, seq in agent_sequences(problem, entries, recorded=False).items():
        prev: str | None = None
        for e in seq:
            task = problem.task(e.task)
            trip = 0.0 if e.task in running else problem.travel_time(agent, prev, task.start_location)
            travel = round(trip, 3)
            out.append(e if e.travel == travel else e.replace(travel=travel))  # a copy only if it changes
            prev = task.end_location
    return out


def _kept_order(
    problem: Problem, order: list[Entry]
) -> tuple[Dag, dict[str, str | None], set[tuple[str, str]]]:
    """The dependencies plus an arc from each task to the next on its agent and on each
    of its resources (in `order`); each task's predecessor on its agent; and the arcs
    that wait for a task's end: dependencies and resources (held to the end)."""
    running = {r.task: r for r in problem.running}
    prev_on_agent: dict[str, str | None] = {}
    last: dict[str, str] = {}
    last_res: dict[str, str] = {}
    g = Dag((e.task for e in order), problem.open_deps())
    to_end = set(problem.open_deps())
    for e in order:
        released = e.task in running and running[e.task].released  # a process holds no agent
        prev = prev_on_agent[e.task] = None if released else last.get(e.agent)
        if not released:
            last[e.agent] = e.task
        if prev is not None:
            g.add_edge(prev, e.task)
        for r in problem.task(e.task).resources:
            if r in last_res:
                g.add_edge(last_res[r], e.task)
                to_end.add((last_res[r], e.task))
            last_res[r] = e.task
    return g, prev_on_agent, to_end


def retime(problem: Problem, entries: list[Entry]) -> list[Entry]:
    """Earliest valid times for a fixed assignment and per-agent order, with real travel.

    Keeps who does what and in which order (per agent and per resource, as in
    `entries`), then starts every task as early as dependencies, travel from the
    agent's previous task, resources and availability allow (running tasks come first
    on their agents, at `now`). Used to turn a
    travel-blind schedule into one that is valid under the problem's travel times.
    """
    running = {r.task: r for r in problem.running}
    order = dispatch_order(problem, entries)  # a topological order: the kept orders make no cycle
    agent_of = {e.task: e.agent for e in order}
    g, prev_on_agent, to_end = _kept_order(problem, order)
    start: dict[str, float] = {}
    end: dict[str, float] = {}
    free: dict[str, float] = {}  # when the task's agent is free again
    travel: dict[str, float] = {}
    for tid in g.topological_order():
        agent = agent_of[tid]
        task = problem.task(tid)
        if tid in running:
            start[tid], travel[tid] = problem.now, 0.0
            end[tid] = problem.now + running[tid].remaining
            free[tid] = problem.released_at(tid, agent, problem.now)
            continue
        prev = prev_on_agent[tid]
        origin = problem.task(prev).end_location if prev else None
        travel[tid] = problem.travel_time(agent, origin, task.start_location)
        ready = problem.ready_time(agent) or 0.0
        at = max(free[prev] if prev else ready, ready) + travel[tid]
        for p in g.predecessors(tid):
            if p != prev or (p, tid) in to_end:  # dependencies and resources wait for the end
                at = max(at, end[p])
        start[tid] = at
        end[tid] = at + task.duration[agent]
        free[tid] = at + task.attended(agent)
    return [
        Entry(
            task=t,
            agent=agent_of[t],
            start=round(start[t], 3),
            end=round(end[t], 3),
            travel=round(travel[t], 3),
        )
        for t in agent_of
    ]
