"""The paper's MILP (Appendix F, Algorithm 2) solved with HiGHS, for faithful comparison.

Variables: x[i,a] (assignment), s[i], c[i] (start, completion), y[i,j,a] (order of
i and j on a), C_max. Constraints: one capable agent per task; c = s + sum x*t;
precedence c_i <= s_j; big-M disjunctions per agent pair; `unavailable_until` via
s_i >= u_a - M(1 - x[i,a]); running tasks fixed, done tasks removed. Unary resources
(not in the paper) get the same big-M disjunction for every pair of tasks that share one.

One deliberate change: taken literally, Algorithm 2's disjunctive pair
constraints order *every* pair of tasks on an agent, even when neither is assigned
to it, which binds tasks on different agents into index order. Here each pair's
disjunction is relaxed by M*(2 - x[i,a] - x[j,a]), the standard formulation, so it
binds only when both tasks are on agent a.

A second: an agent is held only for the attended part of a task (its duration less the
`unattended` process at its end, which the paper does not have), so the disjunctions
order starts and the ends of those parts; a running process its agent has left
(`released`) holds no agent at all. Resources stay held to the completion c.

Travel is folded into durations as the paper does (each task's time includes the
navigation from the agent's start to the task); the answer is then re-timed with the
problem's real travel between consecutive tasks, so the returned schedule is valid.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass
from typing import Any

import highspy

from heron.problem import Entry, Problem, Schedule
from heron.schedule.common import infeasibility_reason, infeasible, lower_bound, retime, span_of


def _quiet_highs() -> highspy.Highs:
    """A Highs instance without its start-up banner on stdout (it would break --json output)."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            h = highspy.Highs()  # type: ignore[no-untyped-call]
            h.setOptionValue("output_flag", False)
    finally:
        os.dup2(saved, 1)
        os.close(saved)
    return h


def _add_resource_disjunctions(
    h: highspy.Highs, problem: Problem, s: dict[str, Any], c: dict[str, Any], big_m: float
) -> None:
    """A unary resource holds one task at a time, whichever agents do them: per pair that
    shares one, a binary orders them (big-M)."""
    holders: dict[str, list[str]] = {}
    for task in problem.open_tasks():
        for res in task.resources:
            holders.setdefault(res, []).append(task.id)
    running = {r.task for r in problem.running}
    for res, users in holders.items():
        for n, i in enumerate(users):
            for j in users[n + 1 :]:
                if i in running or j in running:  # it began before now: the other one after it
                    first, then = (i, j) if i in running else (j, i)
                    h.addConstr(s[then] - c[first] >= 0)
                    continue
                y = h.addBinary(name=f"r[{i},{j},{res}]")
                h.addConstr(s[i] - c[j] + big_m * (1 - y) >= 0)
                h.addConstr(s[j] - c[i] + big_m * y >= 0)


@dataclass
class MilpScheduler:
    name: str = "milp"
    threads: int = 1

    def solve(self, problem: Problem, time_limit: float = 10.0, hint: Schedule | None = None) -> Schedule:  # noqa: ARG002
        t0 = time.perf_counter()
        reason = infeasibility_reason(problem)
        if reason:
            return infeasible(problem, self.name, reason)
        ready = {a: r for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None}
        dur = _durations(problem, ready)
        h = _quiet_highs()
        h.setOptionValue("time_limit", max(0.01, float(time_limit)))
        h.setOptionValue("threads", self.threads)
        h.setOptionValue("random_seed", 0)
        x, s, c = _model(h, problem, dur, ready)
        h.minimize(c["Cmax"])
        status = h.getModelStatus()
        if status == highspy.HighsModelStatus.kInfeasible:
            return infeasible(
                problem,
                self.name,
                "the MILP is infeasible (precedence and availability)",
                time.perf_counter() - t0,
            )
        if h.getInfo().primal_solution_status != 2:
            return Schedule(
                status="UNKNOWN",
                solver=self.name,
                solve_seconds=time.perf_counter() - t0,
                reason=f"HiGHS found no schedule within {time_limit} s ({h.modelStatusToString(status)})",
            )
        chosen = []
        for tid in s:
            agent = max((a for a in ready if (tid, a) in x), key=lambda a: h.val(x[tid, a]))
            chosen.append(Entry(task=tid, agent=agent, start=h.val(s[tid]), end=h.val(c[tid])))
        entries = retime(problem, chosen)
        makespan = span_of(problem, entries)
        proven = (
            status == highspy.HighsModelStatus.kOptimal
            and not any(problem.has_travel(a) for a in ready)
            and makespan <= h.val(c["Cmax"]) + 1e-3  # re-timing kept the model's optimum
        )
        lb = lower_bound(problem)
        return Schedule(
            status="OPTIMAL" if proven else "FEASIBLE",
            makespan=round(makespan, 3),
            lower_bound=round(makespan if proven else min(lb, makespan), 3),
            solve_seconds=time.perf_counter() - t0,
            solver=self.name,
            entries=tuple(entries),
        )


def _durations(problem: Problem, ready: dict[str, float]) -> dict[tuple[str, str], float]:
    """t[i,a] of every open task on every available agent: the paper folds the drive from
    the agent's start into it; a running task keeps what is left of it."""
    running = {r.task: r for r in problem.running}
    dur: dict[tuple[str, str], float] = {}
    for task in problem.open_tasks():
        for agent, seconds in task.duration.items():
            if agent not in ready:
                continue
            if task.id in running:
                dur[task.id, agent] = running[task.id].remaining
            else:
                dur[task.id, agent] = seconds + problem.travel_time(agent, None, task.start_location)
    return dur


def _model(
    h: highspy.Highs, problem: Problem, dur: dict[tuple[str, str], float], ready: dict[str, float]
) -> tuple[dict[tuple[str, str], Any], dict[str, Any], dict[str, Any]]:
    """Algorithm 2's variables and constraints: x[i,a], s[i], c[i] (and c["Cmax"])."""
    tasks = problem.open_tasks()
    running = {r.task: r for r in problem.running}
    big_m = max(ready.values()) + sum(max(d for (t, _), d in dur.items() if t == task.id) for task in tasks)
    x = {k: h.addBinary(name=f"x[{k[0]},{k[1]}]") for k in dur}
    s = {t.id: h.addVariable(lb=problem.now, ub=big_m, name=f"s[{t.id}]") for t in tasks}
    c = {t.id: h.addVariable(lb=problem.now, ub=big_m + big_m, name=f"c[{t.id}]") for t in tasks}
    cmax = h.addVariable(lb=0.0, ub=2 * big_m, name="Cmax")
    for task in tasks:
        lits = [(a, x[task.id, a]) for a in ready if (task.id, a) in x]
        assigned: Any = sum(v for _, v in lits)  # a highspy expression (sum() types it int | Any)
        h.addConstr(assigned == 1)
        h.addConstr(c[task.id] - s[task.id] - sum(dur[task.id, a] * v for a, v in lits) == 0)
        h.addConstr(cmax - c[task.id] >= 0)
        if task.id in running:
            h.addConstr(x[task.id, running[task.id].agent] == 1)
            h.addConstr(s[task.id] == problem.now)
    for a, b in problem.open_deps():
        h.addConstr(s[b] - c[a] >= 0)
    released = {r.task for r in problem.running if r.released}  # processes hold no agent
    for agent in ready:
        mine = [t.id for t in tasks if (t.id, agent) in x and t.id not in released]
        held = {t: _held(problem, t, agent, dur[t, agent]) for t in mine}
        run = problem.running_on(agent)
        if run is not None:  # its running task first (an instant task at now after it too)
            for i in (t for t in mine if t != run.task):
                h.addConstr(s[i] - s[run.task] + big_m * (1 - x[i, agent]) >= held[run.task])
            mine.remove(run.task)
        _add_agent_disjunctions(h, mine, agent, x, s, held, big_m)
        if ready[agent] > 0:
            for i in (t.id for t in tasks if (t.id, agent) in x and t.id not in running):
                h.addConstr(s[i] - ready[agent] + big_m * (1 - x[i, agent]) >= 0)
    _add_resource_disjunctions(h, problem, s, c, big_m)
    return x, s, {**c, "Cmax": cmax}


def _held(problem: Problem, tid: str, agent: str, seconds: float) -> float:
    """Seconds `tid` holds `agent` from its start: `seconds` less the part that runs on
    its own (for a running task, until `released_at`)."""
    if problem.find_running(tid) is not None:
        return problem.released_at(tid, agent, problem.now) - problem.now
    return max(0.0, seconds - problem.task(tid).unattended)


def _add_agent_disjunctions(
    h: highspy.Highs,
    mine: list[str],
    agent: str,
    x: dict[tuple[str, str], Any],
    s: dict[str, Any],
    held: dict[str, float],
    big_m: float,
) -> None:
    """Two tasks both on `agent` do not overlap while they hold it (an unattended end
    does not): y orders them (relaxed unless both are on it)."""
    for n, i in enumerate(mine):
        for j in mine[n + 1 :]:
            y = h.addBinary(name=f"y[{i},{j},{agent}]")
            both = 2 - x[i, agent] - x[j, agent]
            h.addConstr(s[i] - s[j] + big_m * (1 - y) + big_m * both >= held[j])
            h.addConstr(s[j] - s[i] + big_m * y + big_m * both >= held[i])
            h.addConstr(y - x[i, agent] <= 0)
            h.addConstr(y - x[j, agent] <= 0)
