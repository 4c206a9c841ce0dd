"""The default scheduler: OR-Tools CP-SAT, exact, travel-aware, in integer milliseconds.

Model: one optional interval per (task, capable agent), exactly one chosen;
precedence; no overlap per agent; unary resources (an appliance, the knife) shared
by everyone, with one interval per task whoever does it; availability; done tasks
dropped and running tasks fixed. Where an agent has travel times, a circuit over its
tasks orders them and each arc i -> j forces `start_j >= end_i + travel(end_loc_i,
start_loc_j)`, so the optimiser picks the visiting order (the agent may drive ahead
while it waits for a predecessor).

Objective: minimise the makespan; then, with the makespan fixed at its optimum,
improve balance between humans and robots and reduce agent switches along
dependencies (weights `balance_weight`, `switch_weight`). A greedy schedule is the
hint, and the answer if CP-SAT finds nothing in time; above SMALL_TASKS tasks the
assignment search (`heron.schedule.search`) improves that hint first.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from heron.errors import SolverError
from heron.problem import Entry, Problem, ProblemTask, RunningTask, Schedule
from heron.schedule.common import (
    Clock,
    assignment_lp,
    feasible,
    finish_reserve,
    free_from,
    infeasibility_reason,
    infeasible,
    lower_bound,
    retime,
    sequence_travel,
    span_of,
)
from heron.schedule.greedy import best_greedy, greedy_entries, randomized_greedy
from heron.schedule.ortools_cp import cp_model

MS = 1000
#: Above this many tasks per agent, travel circuits are replaced by no-overlap only.
MAX_CIRCUIT_TASKS = 120
#: Up to this many open tasks, one weighted solve replaces the two lexicographic ones.
SMALL_TASKS = 40
#: Up to this many open tasks ("medium"), the makespan phase runs CP-SAT's light search
#: with one worker and the assignment search gets only MEDIUM_SEARCH_SHARE: CP-SAT then
#: proves 50 tasks x 10 agents optimal within 1 s, where two workers with the full search
#: and the assignment search's 40 % did not (2 shared cores, load 12-18, 2026).
MEDIUM_TASKS = 100
MEDIUM_SEARCH_SHARE = 0.1
#: Share of the time left for randomized list schedules (`randomized_greedy`) on medium
#: models; and list schedules per second times tasks (deterministic mode; 100 tasks: about
#: 2.5 ms each on an idle core, 2026).
RANDOM_SHARE = 0.5
CLIMB_TASKS_PER_AGENT = 8
#: Medium models with many tasks per agent (`CpSatScheduler._lns_mode`): the shares of the
#: time left for randomized list schedules, then for HERON's large-neighbourhood search
#: (heron.schedule.lns); CP-SAT's last solve only refines the secondary terms. 100 x 10 at
#: 2 s: 237.3 -> 219.5-219.7, 100 x 5 369.7 -> 358.7, 50 x 5 182.9 -> 175.7 (2 cores,
#: load 2.8-3.6, 2026; with 0.25 and 0.6: 222.4-226.6, 358.5, 177.6).
LNS_RANDOM_SHARE, LNS_OWN_SHARE = 0.1, 0.85
#: Where the longest path times every schedule (no travel, no resources: heron.schedule.tabu),
#: the critical-path tabu search first gets this share of what is left, the LNS then
#: LNS_OWN_SHARE of the rest (100 x 10 at 2 s, mean of three seeds, load 3.3-3.9: 215.1
#: without; 209.7 with 0.3, 205.2 with 0.5, 206.5 with 0.7, 207.8 with 0.9, 2026).
TABU_SHARE = 0.5
GREEDY_RUNS_PER_TASK_SECOND = 20_000
#: Dispatch evaluations per second times tasks (2 cores, 2026: about 30 000).
MOVES_PER_TASK_SECOND = 20_000
#: Share of the time left for the assignment LP on large models (its bound, the guided
#: list schedules and the search's starts all come from it; 2,000 tasks x 5 agents take
#: about 0.4 s, more than 20 % of 2 s, 2026).
LP_SHARE = 0.35
#: Seconds a task that CP-SAT needs at least to load and presolve a large model (and to
#: answer `stop_search`): with less left, the best schedule so far is the answer, as
#: CP-SAT would only overrun the deadline (1,000 tasks x 5 agents: about 0.3 s, 2026).
CPSAT_FLOOR_PER_TASK = 3e-4
#: Deterministic mode's hang guard: wall seconds per second of limit (+ 5 s). CP-SAT's
#: deterministic second took 0.5-25 wall seconds here (no-LP models, loaded machine).
GUARD = 10.0
GUARD_REASON = (
    "the wall-clock guard stopped CP-SAT before its deterministic time limit (a slow or "
    "loaded machine), so this schedule may differ from run to run"
)


#: The first solve of a small model, with the makespan capped at the lower bound
#: (`CpSatScheduler._tight_first`), gets this share of the budget, at most TIGHT_CAP
#: seconds (or TIGHT_DET_CAP deterministic seconds). It proved the paper's graphs
#: optimal in 5-15 ms and random 10-20 task instances infeasible (bound below the
#: optimum) in 2-20 ms, deterministic time <= 0.003 s (2 cores, 2026).
TIGHT_SHARE, TIGHT_CAP, TIGHT_DET_CAP = 0.2, 0.1, 0.02

#: Small models: the light search (`_Model.run`) gets this share of the budget; if it has
#: neither proved the optimum nor infeasibility by then, CP-SAT goes on with probing
#: (PROBING_LEVEL) for the rest, from the light search's best schedule. Over 458 re-plans of
#: bench trials (ten cells, two duration priors) the light search ended within 0.07 of its
#: 1.0 deterministic seconds in 99 % and within 0.1 in all but one, which it did not solve
#: in 1.0 either (chicken 1h1r FloorPlan24 at t = 0 with a slope prior mean of -0.5: the
#: bound at the optimum, 726.376, the best schedule 730.9 after 23 wall seconds; with
#: probing, optimal in 0.2 s). At 0.1 the stall itself took 3.6-15 wall s on the loaded
#: machine (the guard cuts at 15); at 0.05, 5 of 225 re-plans go on, to the same makespans.
LIGHT_SHARE = 0.05
PROBING_LEVEL = 1


#: Seconds CP-SAT may take to answer `stop_search` on a loaded machine, kept free before
#: the deadline on models above SMALL_TASKS: a share of the limit, at most the cap (50 x 5
#: at 2 s once took 2.23 s at load 7-8, 2026, with 22 ms kept).
STOP_SHARE, STOP_CAP = 0.025, 0.05


def stop_allowance(time_limit: float) -> float:
    return min(STOP_CAP, STOP_SHARE * time_limit)


def ms(seconds: float) -> int:
    return round(seconds * MS)


def model_times(problem: Problem) -> list[float]:
    """Every time (s) the model is built from: `now`, ready times, durations, unattended
    parts, running tasks' remaining times and releases, travel times."""
    ready = (problem.ready_time(a) for a in problem.agent_ids())
    values = [problem.now] + [r for r in ready if r is not None]
    for task in problem.open_tasks():
        values += [*task.duration.values(), task.unattended]
    for run in problem.running:
        values += [run.remaining, problem.released_at(run.task, run.agent, problem.now)]
    for table in problem.travel.values():
        values += [t for *_, t in table.between] + list(table.from_start.values())
    return values


def time_grid(problem: Problem) -> tuple[int, bool]:
    """(step, whole) in one pass over the model's times. `step`: the largest step (ms)
    that every time of the model is a multiple of. A schedule with every task as early as
    its predecessors on its agent, its resources and its dependencies allow has all its
    times on this grid, and such a schedule is optimal (the secondary terms depend only on
    who does what), so the optimal makespan is a multiple of it. `whole`: every time is a
    whole number of ms, so the model (in ms) is the problem itself and the lower bound (in
    seconds) is a bound of the model's makespan too."""
    scaled = [t * MS for t in model_times(problem)]
    steps = [round(t) for t in scaled]
    whole = all(abs(t - r) < 1e-6 for t, r in zip(scaled, steps, strict=True))
    return math.gcd(*steps) or 1, whole


@dataclass
class CpSatScheduler:
    name: str = "cpsat"
    workers: int = 2
    seed: int = 0
    balance_weight: int = 1
    switch_weight: int = 1
    secondary_share: float = 0.3
    #: Share of the time left for the assignment search on large models (above SMALL_TASKS;
    #: MEDIUM_SEARCH_SHARE up to MEDIUM_TASKS). Within 2 s CP-SAT found no schedule of its
    #: own at 200 tasks and more, so most of the time goes to the search (2 s, load 8: 500 x 5
    #: gap 2.2 -> 1.8 %, 2,000 x 5 9.9 -> 0.1 % with 0.4 -> 0.7, 2026).
    search_share: float = 0.7
    #: Share of the time left for randomized list schedules on large models.
    random_share: float = RANDOM_SHARE
    #: Bound the search by CP-SAT's deterministic time instead of the clock, so the same
    #: problem always gives the same schedule, however loaded the machine (the wall clock
    #: then only guards against a hang, at `guard` x the limit + 5 s; a schedule cut by it
    #: says so in its `reason`). No phase then reads the clock.
    deterministic: bool = False
    #: The hang guard of deterministic mode, in wall seconds per second of limit.
    guard: float = GUARD
    #: Known pauses, [agent, k, seconds] each: `agent`'s k-th new task takes that much longer
    #: (the oracle's plans, heron.schedule.known_pauses); `start_from` [task, agent, start]
    #: is then the plan the search starts from.
    pauses: Sequence[Any] = ()
    start_from: Sequence[Any] = ()

    def solve(self, problem: Problem, time_limit: float = 10.0, hint: Schedule | None = None) -> Schedule:
        """Every phase takes its share of what is left of `time_limit`, so the call returns
        by then with the best valid schedule found (in deterministic mode the limit is
        CP-SAT's deterministic time and the clock only guards against a hang)."""
        if self.pauses:
            from heron.schedule.known_pauses import solve_with_pauses

            return solve_with_pauses(self, problem, time_limit, hint)
        clock = Clock(self.guard * time_limit + 5.0 if self.deterministic else time_limit)
        reason = infeasibility_reason(problem)
        if reason:
            return infeasible(problem, self.name, reason)
        open_tasks = problem.open_tasks()
        if not open_tasks:
            return Schedule(status="OPTIMAL", makespan=problem.now, lower_bound=problem.now, solver=self.name)
        small = len(open_tasks) <= SMALL_TASKS
        reserve = finish_reserve(len(open_tasks)) + (
            0.0 if small or self.deterministic else stop_allowance(time_limit)
        )
        lb = lower_bound(problem, lp=False)
        model, found = None, None
        if small and problem.stability is None and (hint is None or not hint.has_solution):
            done, lb, model, found = self._tight_first(problem, lb, time_limit, clock, reserve)
            if done is not None:
                return done
        began = clock.elapsed()
        best = greedy_entries(problem)  # a valid answer from the first milliseconds on
        if not small:
            one = clock.elapsed() - began  # about what each list schedule or dispatch takes
            lb, best = self._improve_large(problem, time_limit, clock, lb, (best, one))
        hint_entries = list(hint.entries) if hint is not None and hint.has_solution else found or best
        floor = 0.0 if small or self.deterministic else CPSAT_FLOOR_PER_TASK * len(open_tasks)
        if model is not None:  # the capped model, uncapped, with the load cuts and the hint
            model = model.uncapped(hint_entries)
        elif clock.left() >= reserve + floor:
            model = _Model.build(problem, hint_entries, lb, clock, reserve)
        if model is None or clock.left() < reserve + floor:
            why = "too little time left to build and load the CP-SAT model"
            return self._fallback(problem, best, lb, clock, why)
        if self._lns_mode(problem):
            return self._refine_lns(problem, model, best, lb, clock, reserve)
        return self._solve_model(problem, model, time_limit, clock, reserve, best, lb)

    def _tight_first(
        self, problem: Problem, lb: float, time_limit: float, clock: Clock, reserve: float
    ) -> tuple[Schedule | None, float, _Model | None, list[Entry] | None]:
        """Small models: CP-SAT first with the makespan capped at the lower bound rounded up
        to `time_grid`, without a hint, within its share of the budget (TIGHT_*). With the bound at
        the optimum (the paper's graphs) the windows are tight and the proof 1.5-2x faster.
        OPTIMAL there is the optimum: a schedule within the cap exists, so every
        lexicographic optimum (makespan first) is within it. When every time is a whole ms
        the bound holds for the model too, so no schedule ends before the cap: the makespan
        is fixed at it and only the secondary terms are left (salad and pasta 25-35 %
        faster than with the makespan free below the cap); the load cuts, which the tight
        windows make redundant, are left out (5-10 % faster) and added when uncapping.
        FEASIBLE is a schedule at the optimal makespan, the next solve's hint. INFEASIBLE
        leaves the model as it was: one grid step more on the makespan's lower bound (10 ms)
        proves nothing useful and sent CP-SAT down another path (20 x 5: 0.24 -> 0.51-0.65 s).
        Returns (the answer or None, the bound, the model to reuse, that schedule)."""
        grid, whole = time_grid(problem)
        cap = -(-max(math.ceil(lb * MS - 1e-6), ms(problem.now)) // grid) * grid
        model = _Model.build(problem, [], lb, clock, reserve, cuts=False)
        if model is None:
            return None, lb, None, None
        model.minimise_lexicographic(self.balance_weight, self.switch_weight)
        low = cap if whole else ms(lb) - 1
        model.set_makespan_domain(low, min(cap, model.horizon))
        det = self.deterministic
        budget = (
            min(TIGHT_DET_CAP, TIGHT_SHARE * time_limit)
            if det
            else min(TIGHT_CAP, TIGHT_SHARE * (clock.left() - reserve))
        )
        status, solver = model.run(
            budget, 1, self.seed, clock, light=True, deterministic=det, inprocessing=False
        )
        if status == cp_model.OPTIMAL and not model.travel_relaxed:
            entries = sequence_travel(problem, model.entries(solver))
            return self._result(problem, entries, True, cap / MS, clock), lb, model, None
        return None, lb, model, model.entries(solver) if status == cp_model.FEASIBLE else None

    def _improve_large(
        self, problem: Problem, time_limit: float, clock: Clock, lb: float, plain: tuple[list[Entry], float]
    ) -> tuple[float, list[Entry]]:
        """Large models: the LP bound and its assignment, guided list schedules, then the
        assignment search, each within its share of the time left and only if one list
        schedule (`plain`: it and its seconds) fits in that share. In `_lns_mode` the LNS
        takes the search's place: on the three LNS instances of the benchmark the search's
        schedule was always longer than its start (100 x 10: 244.8 from 239.5; 100 x 5:
        403.0 from 388.9; 50 x 5: 202.5 from 185.4) and took 0.16-0.18 s of 2 s; where the
        longest path times every schedule (`tabu.applies`), the critical-path tabu search
        goes first (TABU_SHARE)."""
        best, one = plain
        det = self.deterministic
        began = clock.elapsed()
        lp_value, preference = assignment_lp(problem, seconds=None if det else LP_SHARE * clock.left())
        lp_cost = clock.elapsed() - began
        lb = max(lb, lp_value)
        if det or 0.15 * clock.left() > 2.5 * one:  # the plain one again, then guided ones
            guided = best_greedy(problem, preference, None if det else Clock(0.15 * clock.left()))
            best = min(best, guided, key=lambda es: span_of(problem, es))
        best = self._randomized(problem, preference, time_limit, clock, (best, one))
        lns = self._lns_mode(problem)
        seconds = None if det else clock.left() * self._search_share(problem)
        if not lns and (seconds is None or seconds >= 1.5 * one):
            from heron.schedule.search import search_assignment  # large models only (networkx)

            searched = search_assignment(
                problem,
                seconds=seconds,
                moves=self._search_moves(time_limit, len(problem.open_tasks())),
                seed=self.seed,
                preference=preference,
                lp_cost=lp_cost,
            )
            best = min(best, searched, key=lambda es: span_of(problem, es))
        if lns:
            from heron.schedule import tabu
            from heron.schedule.lns import improve

            if tabu.applies(problem):
                best = tabu.improve(problem, best, lb, clock, TABU_SHARE * clock.left(), self.seed)
            best = improve(problem, best, lb, clock, LNS_OWN_SHARE * clock.left(), self.seed)
        return lb, best

    def _randomized(
        self,
        problem: Problem,
        preference: dict[tuple[str, str], float],
        time_limit: float,
        clock: Clock,
        plain: tuple[list[Entry], float],
    ) -> list[Entry]:
        """The best of `plain`'s schedule and randomized list schedules (medium models),
        within their share of the time left if a round of them (about 4 list schedules)
        fits in it, or a number of them (deterministic mode)."""
        best, one = plain
        tasks = len(problem.open_tasks())
        lns = self._lns_mode(problem)
        share = LNS_RANDOM_SHARE if lns else self._random_share(tasks, len(free_from(problem)))
        if not share or (not self.deterministic and share * clock.left() <= 6 * one):
            return best
        if self.deterministic:
            runs = max(1, int(time_limit * share * GREEDY_RUNS_PER_TASK_SECOND / tasks))
            randomized = randomized_greedy(problem, preference, self.seed, runs=runs)
        else:
            randomized = randomized_greedy(problem, preference, self.seed, Clock(share * clock.left()))
        return min(best, randomized, key=lambda es: span_of(problem, es))

    def _solve_model(
        self,
        problem: Problem,
        model: _Model,
        time_limit: float,
        clock: Clock,
        reserve: float,
        best: list[Entry],
        lb: float,
    ) -> Schedule:
        """CP-SAT on the built model (one weighted solve on small models; makespan, then a
        refinement with the makespan fixed, on large ones)."""
        small = len(model.task_ids) <= SMALL_TASKS
        secondary = self.balance_weight > 0 or self.switch_weight > 0
        light = len(model.task_ids) <= MEDIUM_TASKS
        workers = 1 if light else self.workers
        det = self.deterministic
        budget = time_limit if self.deterministic else clock.left() - reserve
        if small or not secondary:
            # One solve: makespan first by a weight larger than any secondary value can reach.
            scale = model.minimise_lexicographic(self.balance_weight, self.switch_weight)
            if small:
                status, solver = model.run_escalating(budget, workers, self.seed, clock, deterministic=det)
            else:
                status, solver = model.run(budget, workers, self.seed, clock, light=light, deterministic=det)
        else:
            model.minimise_makespan()
            scale = 1
            first = budget * (1.0 - self.secondary_share)
            status, solver = model.run(first, workers, self.seed, clock, light=light, deterministic=det)
        if status == cp_model.INFEASIBLE:
            why = "no schedule meets the precedence, availability and resource constraints together"
            return infeasible(problem, self.name, why, clock.elapsed())
        if status == cp_model.MODEL_INVALID:
            raise SolverError(f"CP-SAT rejected the model: {model.model.validate()}")
        if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            why = "time limit reached before CP-SAT found a schedule"
            return self._fallback(problem, best, lb, clock, why)
        proven = status == cp_model.OPTIMAL and not model.travel_relaxed
        bound = max(lb, int(solver.best_objective_bound) // scale / MS)
        entries = model.entries(solver)
        remaining = time_limit * self.secondary_share if self.deterministic else clock.left() - reserve
        if secondary and not small and remaining > 0.05:
            model.fix_makespan_and_refine(
                int(solver.value(model.makespan)), self.balance_weight, self.switch_weight, entries
            )
            status2, solver2 = model.run(remaining, workers, self.seed, clock, False, deterministic=det)
            if status2 in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                entries = model.entries(solver2)
        # Travel left out of the model (too many tasks for a circuit): re-time, claim nothing.
        entries = retime(problem, entries) if model.travel_relaxed else sequence_travel(problem, entries)
        if not proven and span_of(problem, best) < span_of(problem, entries):
            entries = best
        if problem.stability is not None and not model.travel_relaxed:  # then keep plans in place
            entries, proven = self._stabilise(model, entries, proven, time_limit, clock, reserve, workers)
            entries = sequence_travel(problem, entries)
        if not proven and small and (det or clock.left() > 0.5):
            bound = max(bound, lower_bound(problem, lp_seconds=None if det else 0.2 * clock.left()))
        return self._result(problem, entries, proven, bound, clock, GUARD_REASON if model.guard_hit else None)

    def _refine_lns(
        self, problem: Problem, model: _Model, best: list[Entry], lb: float, clock: Clock, reserve: float
    ) -> Schedule:
        """`_lns_mode`: the makespan of the search's `best` kept, CP-SAT spends what is left on
        the secondary terms (a makespan solve of the whole model found nothing better in that
        time: at 0.15-0.3 s it often ends before its presolve, 2 cores, load 4, 2026)."""
        entries = best
        secondary = self.balance_weight > 0 or self.switch_weight > 0
        if secondary and clock.left() - reserve > 0.05:
            span_ms = max(ms(e.end) for e in best)
            model.fix_makespan_and_refine(span_ms, self.balance_weight, self.switch_weight, best)
            model.add_hints(best, complete=True)
            status, solver = model.run(clock.left() - reserve, self.workers, self.seed, clock, False)
            if status in (cp_model.OPTIMAL, cp_model.FEASIBLE):
                entries = model.entries(solver)
        return self._result(problem, sequence_travel(problem, entries), False, lb, clock)

    def _lns_mode(self, problem: Problem) -> bool:
        """Medium models with many tasks per agent (those that get randomized list
        schedules), outside deterministic mode and the stability objective: shorter list
        schedules, then HERON's large-neighbourhood search (CP-SAT's light search on the
        whole model found nothing better than its hint on 100 x 10 in 0.6 s)."""
        tasks = len(problem.open_tasks())
        medium = SMALL_TASKS < tasks <= MEDIUM_TASKS
        many = self._random_share(tasks, len(free_from(problem))) > 0
        return not self.deterministic and medium and many and problem.stability is None

    def _result(
        self,
        problem: Problem,
        entries: list[Entry],
        proven: bool,
        bound: float,
        clock: Clock,
        reason: str | None = None,
    ) -> Schedule:
        makespan = span_of(problem, entries)
        return Schedule(
            status="OPTIMAL" if proven else "FEASIBLE",
            makespan=makespan,
            lower_bound=round(makespan if proven else min(bound, makespan), 3),
            solve_seconds=clock.elapsed(),
            solver=self.name,
            entries=tuple(entries),
            reason=reason,
        )

    def _stabilise(
        self,
        model: _Model,
        entries: list[Entry],
        proven: bool,
        time_limit: float,
        clock: Clock,
        reserve: float,
        workers: int,
    ) -> tuple[list[Entry], bool]:
        """The stability objective (heron.schedule.stability); OPTIMAL only if the makespan held."""
        best_ms = max(ms(e.end) for e in entries)
        budget = time_limit * self.secondary_share if self.deterministic else clock.left() - reserve
        if budget <= 0.01 or clock.left() <= reserve:
            return entries, proven
        weights = (self.balance_weight, self.switch_weight)
        light = len(model.task_ids) <= MEDIUM_TASKS  # the same search as the makespan solve
        from heron.schedule.stability import refine_for_stability

        try:
            stable = refine_for_stability(
                model, best_ms, entries, weights, budget, workers, self.seed, clock, self.deterministic, light
            )
        except _OutOfTime:  # the wall clock (a hang guard in deterministic mode) ran out meanwhile
            model.guard_hit |= self.deterministic  # then the answer says it was cut
            return entries, proven
        if stable is None:
            return entries, proven
        return stable, proven and max(ms(e.end) for e in stable) <= best_ms

    def _search_moves(self, time_limit: float, tasks: int) -> int:
        """Moves of the assignment search: bounded by the clock, or in deterministic mode by a
        count that fits the same share of the limit on this kind of machine."""
        if not self.deterministic:
            return 1_000_000
        return max(1, int(time_limit * self._search_share_of(tasks) * MOVES_PER_TASK_SECOND / tasks))

    def _search_share(self, problem: Problem) -> float:
        return self._search_share_of(len(problem.open_tasks()))

    def _random_share(self, tasks: int, agents: int) -> float:
        """Medium models with CLIMB_TASKS_PER_AGENT or more tasks per usable agent only:
        above MEDIUM_TASKS the assignment search does better with that time (200 x 5 at
        2 s: 3.2 % gap without, 3.6 % with 30 %), and with fewer tasks per agent CP-SAT
        needs all of it (50 x 10 at 1 s: proven optimal without, 121.02 for 112.97 with
        the climb at load 6-8, 2026)."""
        many = tasks >= CLIMB_TASKS_PER_AGENT * max(1, agents)
        return self.random_share if tasks <= MEDIUM_TASKS and many else 0.0

    def _search_share_of(self, tasks: int) -> float:
        """Medium models (up to MEDIUM_TASKS) leave most of the time to CP-SAT."""
        return min(self.search_share, MEDIUM_SEARCH_SHARE) if tasks <= MEDIUM_TASKS else self.search_share

    def _fallback(self, problem: Problem, best: list[Entry], lb: float, clock: Clock, why: str) -> Schedule:
        return feasible(
            problem, best, self.name, clock.t0, reason=f"{why}; returning the best schedule found", bound=lb
        )


@dataclass(frozen=True)
class KnownPause:
    """A pause known in advance: `agent`'s `index`-th new task (0-based) takes `seconds` longer."""

    agent: str
    index: int
    seconds: float


class _CpModel(cp_model.CpModel):
    """CpModel without the deprecated camelCase aliases it adds to every instance.

    Building those aliases costs ~0.7 ms a model, a tenth of a small solve; we use the
    snake_case API only.
    """

    def _add_pre_pep8_methods(self) -> None:
        return None


def identical_agents(problem: Problem) -> list[list[str]]:
    """Groups of 2+ interchangeable agents: same kind, same duration for every task (and
    the same incapabilities), same ready time and travel, no running task."""
    busy = {r.agent for r in problem.running}
    groups: dict[tuple[object, ...], list[str]] = {}
    for a in problem.agents:
        ready = problem.ready_time(a.id)
        if a.id in busy or ready is None:
            continue
        durations = tuple(t.duration.get(a.id) for t in problem.open_tasks())
        travel = problem.travel.get(a.id)
        key = (a.kind, ready, durations, travel.model_dump_json() if travel is not None else None)
        groups.setdefault(key, []).append(a.id)
    return [g for g in groups.values() if len(g) > 1]


def canonical(entries: list[Entry], twins: list[list[str]], order: list[str]) -> list[Entry]:
    """`entries` with the agents of each identical group relabelled in the order of their
    first task in `order`, so the hint satisfies the symmetry-breaking constraints."""
    if not twins:
        return entries
    pos = {t: i for i, t in enumerate(order)}
    by_task = {e.task: e for e in entries}
    rename: dict[str, str] = {}
    for group in twins:
        first = {a: min((pos[e.task] for e in entries if e.agent == a and e.task in pos), default=len(pos))
                 for a in group}  # fmt: skip
        rename.update(zip(sorted(group, key=lambda a: (first[a], group.index(a))), group, strict=True))
    return [e.replace(agent=rename.get(e.agent, e.agent)) for e in by_task.values()]


class _OutOfTime(Exception):
    """The clock ran out while the model was being built."""


class _Model:
    """The CP-SAT model of one Problem; built once, re-solved for the secondary objective."""

    @classmethod
    def build(
        cls,
        problem: Problem,
        hint: list[Entry],
        lb: float,
        clock: Clock | None = None,
        reserve: float = 0.0,
        pauses: tuple[KnownPause, ...] = (),
        cuts: bool = True,
    ) -> _Model | None:
        """The model, or None if `clock` (less `reserve`) runs out first: building a model of
        thousands of tasks takes seconds in Python, more than a short limit allows.
        `cuts=False` leaves out the load cuts (`uncapped` adds them)."""
        try:
            return cls(problem, hint, lb, clock, reserve, pauses, cuts)
        except _OutOfTime:
            return None

    def __init__(
        self,
        problem: Problem,
        hint: list[Entry],
        lb: float,
        clock: Clock | None = None,
        reserve: float = 0.0,
        pauses: tuple[KnownPause, ...] = (),
        cuts: bool = True,
    ) -> None:
        self.problem, self.clock, self.reserve = problem, clock, reserve
        self.cuts = cuts
        #: True when some agent's travel is left out of the model (too many tasks for a circuit).
        self.travel_relaxed = False
        #: True when a deterministic solve was stopped by the wall clock before its budget.
        self.guard_hit = False
        #: The weights and scale of the lexicographic objective once set.
        self.lexicographic: tuple[tuple[int, int], int] | None = None
        m = self.model = _CpModel()
        self.task_ids = [t.id for t in problem.open_tasks()]
        self.running = {r.task: r for r in problem.running}
        self.ready = {a: ms(r) for a in problem.agent_ids() if (r := problem.ready_time(a)) is not None}
        horizon = self.horizon = self._horizon(lb) + sum(ms(p.seconds) for p in pauses)
        now = ms(problem.now)
        self.start = {t: m.new_int_var(now, horizon, f"s[{t}]") for t in self.task_ids}
        #: Per task, its end: a variable, or its start plus its one size (`_add_tasks`).
        self.end: dict[str, Any] = {}
        #: Per task, its assignment literal per capable agent; and the durations in ms.
        self.options: dict[str, dict[str, Any]] = {}
        self.x: dict[tuple[str, str], Any] = {}
        self.dur: dict[tuple[str, str], int] = {}
        #: ms the agent is held: the duration minus an unattended process (0 once released)
        self.held: dict[tuple[str, str], int] = {}
        #: A known pause's ms on (task, agent): its seconds x "this is the agent's k-th task".
        self.kth: dict[tuple[str, str], cp_model.IntVar] = {}
        self.pause_ms: dict[tuple[str, str], int] = {}
        #: Per agent with a circuit: its arcs (from task or None = start, to task, literal).
        self.chains: dict[str, list[tuple[str | None, str | None, Any]]] = {}
        self.paused = {p.agent for p in pauses}
        #: The load cuts' "agent takes a new task" literals.
        self.used: dict[str, cp_model.IntVar] = {}
        self._pause_literals(pauses)
        self._add_tasks()
        for a, b in problem.open_deps():
            m.add(self.end[a] <= self.start[b])
        self._add_travel(self.ready)
        self._add_instants()
        self._rank_pauses(pauses)
        self.makespan_low = max(now, ms(lb) - 1)
        self.makespan = m.new_int_var(self.makespan_low, horizon, "makespan")
        before = {a for a, _ in problem.open_deps()}
        for t in self.task_ids:  # a task with a successor ends before that one starts
            if t not in before:
                m.add(self.makespan >= self.end[t])
        if cuts:
            self._add_load_cuts(self.running)
        paused = {p.agent for p in pauses}
        self.twins = [g for g in identical_agents(problem) if not paused & set(g)]
        self._break_symmetry()
        self._hint(hint)

    def _break_symmetry(self) -> None:
        """Identical agents are interchangeable: of a group (a0, a1, ...), a_k may take a
        task only if a_(k-1) took an earlier one (in task order), which keeps one of the
        k! relabellings of every schedule. used[k][i]: a_k has a task among the first i."""
        m = self.model
        free = [t for t in self.task_ids if t not in self.running]
        for group in self.twins:
            before: list[Any] | None = None
            for k, agent in enumerate(group):
                self._check_clock()
                used, prev = [], None
                for i, tid in enumerate(free):
                    lit = self.options[tid].get(agent)
                    u = m.new_bool_var(f"sym[{agent},{i}]")
                    parts = [lit] if lit is not None else []
                    if prev is not None:
                        parts.append(prev)
                        m.add_implication(prev, u)
                    if lit is not None:
                        m.add_implication(lit, u)
                        if k > 0:
                            if i == 0:
                                m.add(lit == 0)
                            else:
                                m.add_implication(lit, before[i - 1])  # type: ignore[index]
                    m.add_bool_or([*parts, u.negated()])
                    used.append(u)
                    prev = u
                before = used

    def _check_clock(self) -> None:
        if self.clock is not None and self.clock.left() < self.reserve:
            raise _OutOfTime

    def _horizon(self, lb: float) -> int:
        """Latest end worth modelling: everything in a row on its slowest agent, with travel."""
        p, running, ready = self.problem, self.running, self.ready
        max_travel = {a: self._max_travel(a) for a in ready}
        horizon = max(ready.values(), default=ms(p.now)) + sum(
            max(ms(running[t.id].remaining) if t.id in running else ms(d) for d in t.duration.values())
            + max((max_travel[a] for a in t.duration if a in ready), default=0)
            for t in p.open_tasks()
        )
        return max(horizon, ms(p.now), ms(lb)) + 1

    def _add_tasks(self) -> None:
        """One optional interval per (task, capable agent), exactly one chosen; no overlap
        per agent and per resource; ready times; running tasks fixed at now."""
        per_agent: dict[str, list[cp_model.IntervalVar]] = {a: [] for a in self.ready}
        per_resource: dict[str, list[cp_model.IntervalVar]] = {}
        for n, task in enumerate(self.problem.open_tasks()):
            if n % 64 == 0:
                self._check_clock()
            options = self._add_options(task)
            for agent, iv in options.items():
                held = self.held[task.id, agent]
                if held == self.dur[task.id, agent]:
                    per_agent[agent].append(iv)
                elif held > 0:  # an unattended process holds its agent for the start only
                    per_agent[agent].append(self._held_interval(task.id, agent, held))
            if task.resources:
                iv = self._task_interval(task.id, options)
                for res in task.resources:
                    per_resource.setdefault(res, []).append(iv)
        for intervals in (*per_agent.values(), *per_resource.values()):
            if len(intervals) > 1:
                self.model.add_no_overlap(intervals)

    def _task_interval(self, tid: str, options: dict[str, cp_model.IntervalVar]) -> cp_model.IntervalVar:
        """`tid`'s one present interval, whoever does it, for the no-overlap of its resources.
        With an optional interval per option there, CP-SAT does not see that one of them
        is present, so it cannot add up a resource's work: egg salad's four 25 s slices
        on the one knife, 3 humans + 3 robots, stopped at 117.68 s with a bound of 47.77 s."""
        if len(options) == 1:
            return next(iter(options.values()))
        m = self.model
        sizes = [self.dur[tid, a] for a in options]
        if isinstance(self.end[tid], cp_model.IntVar):  # options of different sizes, or a known pause
            most = max(sizes) + max((self.pause_ms.get((tid, a), 0) for a in options), default=0)
            size = m.new_int_var(min(sizes), most, f"size[{tid}]")
            return m.new_interval_var(self.start[tid], size, self.end[tid], f"task[{tid}]")
        return m.new_fixed_size_interval_var(self.start[tid], sizes[0], f"task[{tid}]")

    def _add_instants(self) -> None:
        """An instant (a task that takes no time, or none of its agent's) is not inside
        another task of its agent or of one of its resources: it is at that task's start
        or end, or outside (after a running task, which began before now). CP-SAT's
        no-overlap lets a size-0 interval sit anywhere, so each such pair gets its own
        disjunction (an agent with a circuit orders its tasks already)."""
        p, m = self.problem, self.model
        closure: dict[str, set[str]] | None = None
        holders: dict[str, list[str]] = {}
        for task in p.open_tasks():
            for res in task.resources:
                holders.setdefault(res, []).append(task.id)
        for (z, agent), held in list(self.held.items()):
            if z in self.running:  # at now, before every new task; beside the other running ones
                continue
            instant_on_agent = held == 0 and agent not in self.chains
            instant_on_resource = self.dur[z, agent] == 0 and bool(p.task(z).resources)
            if not (instant_on_agent or instant_on_resource):
                continue
            if closure is None:
                closure = p.open_dag().descendants()
            pairs: list[tuple[str, Any, list[Any]]] = []  # other task, when it frees, condition
            if instant_on_agent:
                for b in self.task_ids:
                    if b != z and self.held.get((b, agent), 0) > 0:
                        pairs.append((b, self.start[b] + self.held[b, agent], [self._lit(b, agent)]))
            if instant_on_resource:
                shared = {b for res in p.task(z).resources for b in holders[res] if b != z}
                pairs += [(b, self.end[b], []) for b in sorted(shared, key=self.task_ids.index)]
            for b, free, cond in pairs:
                if b in closure[z] or z in closure[b]:  # the dependencies order them
                    continue
                when = [lit for lit in (self._lit(z, agent), *cond) if lit is not None]
                if b in self.running:  # it started before now: an instant at now comes after it
                    m.add(self.start[z] >= free).only_enforce_if(when)
                    continue
                before = m.new_bool_var(f"instant[{z},{b},{agent}]")
                m.add(self.start[z] <= self.start[b]).only_enforce_if([*when, before])
                m.add(self.start[z] >= free).only_enforce_if([*when, before.negated()])

    def _lit(self, tid: str, agent: str) -> Any:
        """The literal "`agent` does `tid`", or None when nobody else can (always true)."""
        return self.x[tid, agent] if len(self.options[tid]) > 1 else None

    def _add_options(self, task: ProblemTask) -> dict[str, cp_model.IntervalVar]:
        """`task`'s interval per capable agent, its literals, durations, held times and end.

        Options of different sizes have their own ends (start + size), tied to the task's
        end only when chosen: with one end variable shared by options of different sizes
        OR-Tools 9.15 proved 2.75 and 2.85 optimal on a 5-task model where 2.25 is feasible,
        under most settings (tests/test_schedule_regressions.py). When every option has the
        same size (no known pause), the end is the start plus it, with no variable; a task
        only one agent can do has no literal (the constant true) and a present interval.
        Both shrink CP-SAT's presolve: the paper's graphs 20-25 % faster (2 cores, 2026)."""
        m, running, tid = self.model, self.running, task.id
        now = ms(self.problem.now)
        sizes = {
            a: ms(running[tid].remaining) if tid in running else ms(seconds)
            for a, seconds in task.duration.items()
            if a in self.ready
        }
        same = len(set(sizes.values())) == 1 and not any((tid, a) in self.kth for a in sizes)
        only = len(sizes) == 1
        self.end[tid] = (
            self.start[tid] + next(iter(sizes.values()))
            if same
            else m.new_int_var(now, self.horizon, f"e[{tid}]")
        )
        lits = self.options[tid] = self._option_literals(tid, list(sizes))
        out = {}
        start, unattended = self.start[tid], ms(task.unattended)
        for agent, d in sizes.items():
            lit = lits[agent]
            extra = self._extra(tid, agent) if self.kth else 0
            if not isinstance(extra, int):  # a known pause: the size is a variable
                iv = m.new_optional_interval_var(start, d + extra, self.end[tid], lit, f"i[{tid},{agent}]")
            elif only:
                iv = m.new_fixed_size_interval_var(start, d, f"i[{tid},{agent}]")
            else:
                iv = m.new_optional_fixed_size_interval_var(start, d, lit, f"i[{tid},{agent}]")
            if not same and isinstance(extra, int):
                m.add(self.end[tid] == start + d).only_enforce_if(lit)
            self.x[tid, agent], self.dur[tid, agent], out[agent] = lit, d, iv
            if tid in running:
                self.held[tid, agent] = ms(self.problem.released_at(tid, agent, self.problem.now)) - now
            else:
                self.held[tid, agent] = max(0, d - unattended)
                if self.ready[agent] > now:  # every start is >= now anyway
                    m.add(start >= self.ready[agent]).only_enforce_if(lit)
        if len(lits) > 2:
            m.add_exactly_one(lits.values())
        if tid in running:
            m.add(lits[running[tid].agent] == 1)
            m.add(self.start[tid] == now)
        return out

    def _option_literals(self, tid: str, agents: list[str]) -> dict[str, Any]:
        """Per agent, the literal "`agent` does `tid`": the constant true for one agent; a
        variable and its negation for two (exactly one by construction); else a variable
        each (with `add_exactly_one`, added by the caller)."""
        m = self.model
        if len(agents) == 1:
            return {agents[0]: m.new_constant(1)}
        if len(agents) == 2:
            first = m.new_bool_var(f"x[{tid},{agents[0]}]")
            return {agents[0]: first, agents[1]: first.negated()}
        return {a: m.new_bool_var(f"x[{tid},{a}]") for a in agents}

    def _pause_literals(self, pauses: tuple[KnownPause, ...]) -> None:
        """kth[t, p]: task t is person p's k-th new task, so it takes p's pause longer."""
        for pause in pauses:
            for task in self.problem.open_tasks():
                if task.id not in self.running and pause.agent in task.duration and pause.agent in self.ready:
                    key = (task.id, pause.agent)
                    self.kth[key] = self.model.new_bool_var(f"kth[{task.id},{pause.agent}]")
                    self.pause_ms[key] = ms(pause.seconds)

    def _extra(self, task: str, agent: str) -> Any:
        """The known pause's ms on `task` for `agent` (0, or seconds x its k-th literal)."""
        key = (task, agent)
        return self.pause_ms[key] * self.kth[key] if key in self.kth else 0

    def _rank_pauses(self, pauses: tuple[KnownPause, ...]) -> None:
        """kth[t, p] holds exactly when p does t with exactly k of p's new tasks before it:
        the rank follows the arcs of p's circuit (first task rank 0, each arc + 1)."""
        m = self.model
        for pause in pauses:
            chain = self.chains.get(pause.agent)
            mine = [t for t in self.task_ids if (t, pause.agent) in self.kth]
            if chain is None:  # no circuit (too many tasks): the pause is not modelled
                for t in mine:
                    m.add(self.kth[t, pause.agent] == 0)
                continue
            rank = {t: m.new_int_var(0, len(mine), f"rank[{pause.agent},{t}]") for t in mine}
            for a, b, lit in chain:  # a running task (no rank) is not a new one: next is rank 0
                if b in rank:
                    m.add(rank[b] == (rank[a] + 1 if a in rank else 0)).only_enforce_if(lit)
            for t in mine:
                xt, kth = self.x[t, pause.agent], self.kth[t, pause.agent]
                m.add_implication(kth, xt)
                m.add(rank[t] == pause.index).only_enforce_if(kth)
                m.add(rank[t] != pause.index).only_enforce_if([xt, kth.negated()])

    def _held_interval(self, tid: str, agent: str, held: int) -> cp_model.IntervalVar:
        """The part of `tid` that holds `agent` (its start), a known pause included."""
        m, extra, lit = self.model, self._extra(tid, agent), self.x[tid, agent]
        if isinstance(extra, int):
            return m.new_optional_fixed_size_interval_var(self.start[tid], held, lit, f"h[{tid},{agent}]")
        free = m.new_int_var(0, self.horizon, f"free[{tid},{agent}]")
        m.add(free == self.start[tid] + held + extra)
        return m.new_optional_interval_var(self.start[tid], held + extra, free, lit, f"h[{tid},{agent}]")

    def _add_load_cuts(self, running: dict[str, RunningTask]) -> None:
        """Redundant per-agent cut (helps on large instances): an agent that takes any new
        task works from when it is free (ready, and its running task over) for its load."""
        m = self.model
        for agent, free in free_from(self.problem).items():
            self._check_clock()
            load = [self.held[k] * lit for k, lit in self.x.items() if k[1] == agent and k[0] not in running]
            if not load:
                continue
            used = self.used[agent] = m.new_bool_var(f"used[{agent}]")
            for (t, a), lit in self.x.items():
                if a == agent and t not in running:
                    m.add_implication(lit, used)
            m.add(ms(free) + sum(load) <= self.makespan).only_enforce_if(used)

    def _max_travel(self, agent: str) -> int:
        table = self.problem.travel.get(agent)
        if table is None:
            return 0
        values = [t for *_, t in table.between] + list(table.from_start.values())
        return ms(max(values, default=0.0))

    def _add_travel(self, ready: dict[str, int]) -> None:
        """Per agent with travel: a circuit over its optional tasks, arcs weighted by travel."""
        p, m = self.problem, self.model
        running = {r.task: r for r in p.running}
        closure = None
        for agent in ready:
            if not p.has_travel(agent) and agent not in self.paused:  # a known pause needs its order
                continue
            mine = [
                t
                for t in self.task_ids
                if (t, agent) in self.x
                and (t not in running or (running[t].agent == agent and not running[t].released))
            ]
            if len(mine) > MAX_CIRCUIT_TASKS:  # travel is then relaxed: the answer is re-timed
                self.travel_relaxed = True
                continue
            if not mine:
                continue
            if closure is None:
                closure = p.open_dag().descendants()
            node = {t: i + 1 for i, t in enumerate(mine)}
            chain = self.chains[agent] = []
            empty = m.new_bool_var(f"empty[{agent}]")
            arcs: list[tuple[int, int, Any]] = [(0, 0, empty)]
            for t in mine:
                lit = self.x[t, agent]
                m.add_implication(lit, empty.negated())
                arcs.append((node[t], node[t], lit.negated()))
                first = m.new_bool_var(f"first[{agent},{t}]")
                last = m.new_bool_var(f"last[{agent},{t}]")
                arcs += [(0, node[t], first), (node[t], 0, last)]
                chain.append((None, t, first))
                travel = ms(p.travel_time(agent, None, p.task(t).start_location))
                if t in running:
                    m.add(first == 1)
                else:
                    m.add(self.start[t] >= ready[agent] + travel).only_enforce_if(first)
            for a in mine:
                self._check_clock()
                for b in mine:
                    if a == b or a in closure[b] or b in running:
                        continue
                    lit = m.new_bool_var(f"arc[{agent},{a},{b}]")
                    arcs.append((node[a], node[b], lit))
                    chain.append((a, b, lit))
                    gap = ms(p.travel_time(agent, p.task(a).end_location, p.task(b).start_location))
                    free = (
                        self.end[a]
                        if self.held[a, agent] == self.dur[a, agent]
                        else self.start[a] + self.held[a, agent] + self._extra(a, agent)
                    )
                    m.add(self.start[b] >= free + gap).only_enforce_if(lit)
                    if a in running:  # the move after a running task waits for the agent's ready time
                        m.add(self.start[b] >= ready[agent] + gap).only_enforce_if(lit)
            m.add_circuit(arcs)
            self._rank_instants(agent, mine, closure)
            self._add_reach_overlap(agent, mine, closure)

    def _rank_instants(self, agent: str, mine: list[str], closure: dict[str, set[str]]) -> None:
        """The circuit's order keeps the dependencies also among tasks at one instant: with
        instants, a chain u -> ... -> v (maybe through other agents) can end at u's start,
        and arcs of equal times could put v before u, timing travel in an order the
        dependencies forbid. A rank that grows along the circuit, smaller at u than at v."""
        instants = [u for u in mine if self.dur[u, agent] == 0 and closure[u] & set(mine)]
        if not instants:
            return
        m = self.model
        rank = {t: m.new_int_var(0, len(mine), f"order[{agent},{t}]") for t in mine}
        for a, b, lit in self.chains[agent]:
            if a is not None and b is not None:
                m.add(rank[b] >= rank[a] + 1).only_enforce_if(lit)
        for u in instants:
            for v in mine:
                if v in closure[u]:
                    when = [lit for lit in (self._lit(u, agent), self._lit(v, agent)) if lit is not None]
                    m.add(rank[u] < rank[v]).only_enforce_if(when)

    def _add_reach_overlap(self, agent: str, mine: list[str], closure: dict[str, set[str]]) -> None:
        """Redundant: `agent`'s tasks, each begun by the shortest trip that can lead to it,
        do not overlap. Its previous task (or its start) is at least that far away, so the
        stretch [start - trip, free] is the agent's alone; no-overlap then counts travel in
        its energy reasoning, which the circuit's arcs alone do not (baking's bound 130 s,
        its optimum 154 s: about 20 s of the gap are trips to the pickups)."""
        p, m, running = self.problem, self.model, self.running
        intervals = []
        for b in mine:
            held = self.held[b, agent]
            if held <= 0:
                continue
            if b in running:
                trip = 0
            else:
                loc = p.task(b).start_location
                trips = [p.travel_time(agent, None, loc)] + [
                    p.travel_time(agent, p.task(a).end_location, loc)
                    for a in mine
                    if a != b and a not in closure[b]
                ]
                trip = ms(min(trips))
            size, end = held + self._extra(b, agent), self.start[b] + held
            if not isinstance(size, int):  # a known pause: the end is a variable of its own
                end = m.new_int_var(0, self.horizon, f"r_end[{b},{agent}]")
                m.add(end == self.start[b] + size)
            lit = self.x[b, agent]
            intervals.append(
                m.new_optional_interval_var(self.start[b] - trip, size + trip, end, lit, f"r[{b},{agent}]")
            )
        if len(intervals) > 1:
            m.add_no_overlap(intervals)

    def _hint(self, hint: list[Entry], check: bool = True, complete: bool = False) -> None:
        """Hint `hint`'s starts and agents (`check`: stop if the build's clock runs out);
        `complete`: its ends, the makespan and the load cuts' `used` too, so that without
        twins or travel CP-SAT takes the hint as a solution at once instead of repairing it.
        Written to the proto in one go (`add_hint` costs ~15 us a call)."""
        hint = canonical(hint, self.twins, [t for t in self.task_ids if t not in self.running])
        by_task = {e.task: e for e in hint}
        index: list[int] = []
        values: list[int] = []
        for n, tid in enumerate(self.task_ids):
            if check and n % 64 == 0:
                self._check_clock()
            e = by_task.get(tid)
            if e is None:
                continue
            index.append(self.start[tid].index)
            values.append(ms(e.start))
            if complete and isinstance(self.end[tid], cp_model.IntVar):
                index.append(self.end[tid].index)
                values.append(ms(e.end))
            for agent, lit in self.options[tid].items() if len(self.options[tid]) > 1 else ():
                if isinstance(lit, cp_model.IntVar):  # not a negation (two agents: the first's)
                    index.append(lit.index)
                    values.append(int(agent == e.agent))
        if complete and len(by_task) == len(self.task_ids):
            index.append(self.makespan.index)
            values.append(max(ms(e.end) for e in hint))
            busy = {e.agent for e in hint if e.task not in self.running}
            for agent, used in self.used.items():
                index.append(used.index)
                values.append(int(agent in busy))
        if index:  # an empty hint stays absent (even an empty one changes CP-SAT's start)
            proto = self.model.proto.solution_hint
            proto.vars.extend(index)
            proto.values.extend(values)

    def uncapped(self, hint: list[Entry]) -> _Model | None:
        """This model with its own makespan range again, the load cuts and `hint`; None if
        the clock runs out while adding the cuts."""
        try:
            if not self.cuts:
                self._add_load_cuts(self.running)
                self.cuts = True
        except _OutOfTime:
            return None
        self.set_makespan_domain(self.makespan_low, self.horizon)
        self.add_hints(hint)
        return self

    def add_hints(self, hint: list[Entry], complete: bool = False) -> None:
        """Replace the hint by `hint`'s starts and agents (`complete`: see `_hint`)."""
        self.model.clear_hints()  # type: ignore[no-untyped-call]
        self._hint(hint, check=False, complete=complete)

    def set_makespan_domain(self, low: int, high: int) -> None:
        """The makespan's range in ms, at least `makespan_low` (the proto domain is edited)."""
        domain = self.model.proto.variables[self.makespan.index].domain
        low = max(self.makespan_low, low)
        domain[0], domain[len(domain) - 1] = low, max(low, high)

    def minimise_makespan(self) -> None:
        self.model.minimize(self.makespan)

    def minimise_lexicographic(self, balance_weight: int, switch_weight: int) -> int:
        """Minimise makespan * scale + secondary, scale > any secondary value; return scale."""
        if self.lexicographic is not None and self.lexicographic[0] == (balance_weight, switch_weight):
            return self.lexicographic[1]  # already the objective (the capped solve's model)
        terms, worst = self._secondary(balance_weight, switch_weight)
        scale = worst + 1
        self.model.minimize(scale * self.makespan + (sum(terms) if terms else 0))
        self.lexicographic = ((balance_weight, switch_weight), scale)
        return scale

    def fix_makespan_and_refine(
        self, makespan_ms: int, balance_weight: int, switch_weight: int, best: list[Entry]
    ) -> None:
        """Keep the makespan, then minimise imbalance (ms) and agent switches."""
        self.model.add(self.makespan <= makespan_ms)
        self.model.clear_hints()  # type: ignore[no-untyped-call]
        self._hint(best, check=False)
        terms, _ = self._secondary(balance_weight, switch_weight)
        self.model.minimize(sum(terms) if terms else 0)

    def _secondary(self, balance_weight: int, switch_weight: int) -> tuple[list[Any], int]:
        """Imbalance between human and robot busy time and switches along dependencies.

        Both count in whole seconds (a switch weighs as one second of imbalance): proving
        the optimum of a millisecond imbalance took CP-SAT ~25x longer on 5-agent models
        (random 10 tasks x 5 agents: 180 ms -> 8 ms). Returns the weighted terms and
        their largest sum.
        """
        m, p = self.model, self.problem
        if not balance_weight and not switch_weight:
            return [], 0
        seconds = {k: round(d / MS) for k, d in self.dur.items()}
        total = sum(max(seconds[tid, a] for a in self.options[tid]) for tid in self.task_ids)
        worst = 0
        busy: dict[str, Any] = {}
        kinds = {a.id: a.kind for a in p.agents}
        for kind in ("human", "robot"):
            mine = [k for k in self.x if kinds[k[1]] == kind]
            lits, weights = [self.x[k] for k in mine], [seconds[k] for k in mine]
            busy[kind] = cp_model.LinearExpr.weighted_sum(lits, weights)
        terms = []
        if balance_weight and all(any(a.kind == k for a in p.agents) for k in ("human", "robot")):
            imbalance = m.new_int_var(0, total, "imbalance")
            m.add(imbalance >= busy["human"] - busy["robot"])
            m.add(imbalance >= busy["robot"] - busy["human"])
            terms.append(balance_weight * imbalance)
            worst += balance_weight * total
        if switch_weight:
            for a, b in p.open_deps():
                terms.append(switch_weight * self._switch(a, b))
                worst += switch_weight
        return terms, worst

    def _switch(self, a: str, b: str) -> Any:
        """1 when `a` and `b` go to different agents (0/1, or an expression of the model):
        a literal >= x[a, g] - x[b, g] for every agent g. When one of the two tasks has one
        agent only, it is 1 - (the other's literal for that agent), or a constant, with no
        variable or constraint of its own (a smaller model: the paper's graphs have many
        human-only tasks)."""
        one_a, one_b = len(self.options[a]) == 1, len(self.options[b]) == 1
        if one_a or one_b:
            agent = next(iter(self.options[a] if one_a else self.options[b]))
            other = self.options[b if one_a else a].get(agent)
            return 1 if other is None else 1 - other
        m = self.model
        sw = m.new_bool_var(f"switch[{a},{b}]")
        for agent, xa in self.options[a].items():
            xb = self.options[b].get(agent)
            if xb is None:
                m.add_implication(xa, sw)
            else:  # sw >= xa - xb, as a clause
                m.add_bool_or([xa.negated(), xb, sw])
        return sw

    def run(
        self,
        time_limit: float,
        workers: int,
        seed: int,
        clock: Clock,
        presolve: bool = True,
        light: bool = False,
        deterministic: bool = False,
        inprocessing: bool = True,
        probing: int = 0,
    ) -> tuple[Any, cp_model.CpSolver]:
        """Solve within `time_limit` and what `clock` leaves; `presolve=False` for the refinement.

        `light` (small models): no LP relaxation, probing or symmetry detection. On the
        paper's graphs and on random DAGs of up to 40 tasks this proves optimality 1.5-20x
        sooner (the travel-aware salad: 2.7 s -> 0.2 s). Not `max_presolve_iterations=1`:
        with these and a solution hint, OR-Tools 9.15 claims a false optimum
        (docs/upstream-cpsat-false-optimum.md). `inprocessing=False` (the capped first
        solve): no SAT inprocessing (vivification, subsumption between restarts), which on
        such short searches costs more than it saves (baking: CP-SAT's wall time 13 -> 8 ms,
        the other paper graphs within noise, 2 cores, 2026). CP-SAT's own limit can overrun
        on large models (loading, presolve), so a timer also stops the search at the deadline.
        `probing`: the probing level of a light search (`run_escalating`).
        """
        solver = cp_model.CpSolver()
        solver.parameters.cp_model_presolve = presolve
        if light:
            solver.parameters.linearization_level = 0
            solver.parameters.cp_model_probing_level = probing
            solver.parameters.symmetry_level = 0
        if not inprocessing:
            solver.parameters.use_sat_inprocessing = False
        if deterministic:
            solver.parameters.max_deterministic_time = max(0.01, time_limit)
            wall = clock.left()  # the clock only guards against a hang
        else:
            wall = min(time_limit, clock.left() - self.reserve)
        wall = max(0.005, wall)
        solver.parameters.max_time_in_seconds = wall
        solver.parameters.num_workers = workers
        solver.parameters.random_seed = seed
        if len(self.task_ids) <= SMALL_TASKS:  # small models keep their limit; a thread costs ~1 ms
            status = solver.solve(self.model)
        else:
            guard = threading.Timer(wall + 0.02, solver.stop_search)
            guard.start()
            try:
                status = solver.solve(self.model)
            finally:
                guard.cancel()
        if deterministic and status not in (cp_model.OPTIMAL, cp_model.INFEASIBLE):
            self.guard_hit |= solver.deterministic_time < 0.99 * solver.parameters.max_deterministic_time
        return status, solver

    def run_escalating(
        self, budget: float, workers: int, seed: int, clock: Clock, deterministic: bool = False
    ) -> tuple[Any, cp_model.CpSolver]:
        """Small models: the light search within LIGHT_SHARE of `budget`; unless it proved
        the optimum or infeasibility, the light search with probing for the rest, hinted
        with the best schedule so far. Probing costs 1.57x on the re-plans the light
        search solves (225 re-plans of bench trials, `docs/bench_issue18.md`), so it comes
        in only where that search stalls: there the bound is often at the optimum and the
        light search cannot find a schedule that meets it (the one stove's order of a long
        and a short heat)."""
        first = LIGHT_SHARE * budget
        status, solver = self.run(first, workers, seed, clock, light=True, deterministic=deterministic)
        if status in (cp_model.OPTIMAL, cp_model.INFEASIBLE, cp_model.MODEL_INVALID) or self.guard_hit:
            return status, solver
        used = solver.deterministic_time if deterministic else solver.wall_time
        rest = budget - used if deterministic else min(budget - used, clock.left() - self.reserve)
        if rest <= 0:
            return status, solver
        if status == cp_model.FEASIBLE:
            self.add_hints(self.entries(solver))
        status2, solver2 = self.run(
            rest, workers, seed, clock, light=True, deterministic=deterministic, probing=PROBING_LEVEL
        )
        if status2 in (cp_model.OPTIMAL, cp_model.INFEASIBLE, cp_model.MODEL_INVALID):
            return status2, solver2
        if status2 == cp_model.FEASIBLE and (
            status != cp_model.FEASIBLE or solver2.objective_value <= solver.objective_value
        ):
            return status2, solver2
        return status, solver

    def entries(self, solver: cp_model.CpSolver) -> list[Entry]:
        out = []
        for tid in self.task_ids:
            agent = next(a for a, lit in self.options[tid].items() if solver.value(lit))
            out.append(
                Entry(
                    task=tid,
                    agent=agent,
                    start=solver.value(self.start[tid]) / MS,
                    end=solver.value(self.end[tid]) / MS,
                )
            )
        return out
