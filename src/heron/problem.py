"""The scheduler's input (`Problem`) and output (`Schedule`), and the schedule validator.

A Problem is self-contained and JSON-serialisable (see the README's file format),
so `heron solve problem.json` schedules any instance. Times are seconds.
"""

from __future__ import annotations

import heapq
import itertools
import json
from collections.abc import Iterable, Iterator
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, ValidationError, model_validator

from heron.dag import Dag, find_cycle
from heron.errors import ProblemError, ScheduleError, closest_names
from heron.io import format_validation_error, read_data_file
from heron.limits import env_name, limit
from heron.model import AgentKind, Frozen, first_duplicate

if TYPE_CHECKING:
    import networkx as nx

#: Tolerance of the validator, seconds: schedulers work in integer milliseconds.
TIME_TOLERANCE = 2e-3


class ProblemAgent(Frozen):
    id: str = Field(min_length=1)
    kind: AgentKind


class ProblemTask(Frozen):
    """A task: its duration per capable agent, where its work starts and ends, what it holds."""

    id: str = Field(min_length=1)
    duration: dict[str, float]
    location: str | tuple[str, str] | None = None
    resources: tuple[str, ...] = Field(
        (), description="unary resources held for the whole task (an appliance, the knife)"
    )
    unattended: float = Field(
        0.0,
        ge=0,
        description="seconds at the end of the task that run on their own (a pot boiling): "
        "the agent is free again after duration - unattended, the resources stay held",
    )

    @model_validator(mode="after")
    def _sane_durations(self) -> ProblemTask:
        for agent, seconds in self.duration.items():
            check_seconds(seconds, f"task {self.id!r}: duration for agent {agent!r}")
        return self

    @model_validator(mode="after")
    def _unattended_fits(self) -> ProblemTask:
        for agent, seconds in self.duration.items():
            if self.unattended > seconds + 1e-9:
                raise ValueError(
                    f"task {self.id!r}: unattended {self.unattended} s is longer than its "
                    f"{seconds} s on {agent!r}; it must be part of the duration"
                )
        return self

    def scaled(self, agent: str, factor: float, base: float | None = None) -> float:
        """The duration on `agent` with the agent's own part scaled by `factor` (a person's
        speed, a robot's calibration); an unattended process takes what it takes."""
        seconds = self.duration[agent] if base is None else base
        return round(max(0.0, seconds - self.unattended) * factor + min(self.unattended, seconds), 3)

    def attended(self, agent: str) -> float:
        """Seconds `agent` is occupied by this task (its duration minus the unattended part;
        0 for an agent that cannot do it)."""
        return max(0.0, self.duration.get(agent, 0.0) - self.unattended)

    @property
    def start_location(self) -> str | None:
        return self.location[0] if isinstance(self.location, tuple) else self.location

    @property
    def end_location(self) -> str | None:
        return self.location[1] if isinstance(self.location, tuple) else self.location


def check_seconds(seconds: float, what: str) -> None:
    """A time in seconds must be finite (pydantic checks), non-negative and below the size limit."""
    if seconds < 0:
        raise ValueError(f"{what} is negative ({seconds}); times are seconds >= 0")
    most = limit("max_seconds")
    if seconds > most:
        raise ValueError(
            f"{what} is {seconds:g} s, over the limit of {most:g} s; "
            f"raise {env_name('max_seconds')} if it is right"
        )


class AgentTravel(Frozen):
    """Travel seconds of one agent: from its start pose, and between locations."""

    from_start: dict[str, float] = {}
    between: tuple[tuple[str, str, float], ...] = ()

    @model_validator(mode="after")
    def _sane_times(self) -> AgentTravel:
        for loc, seconds in self.from_start.items():
            check_seconds(seconds, f"travel from the start to {loc!r}")
        for a, b, seconds in self.between:
            check_seconds(seconds, f"travel from {a!r} to {b!r}")
        return self

    @cached_property
    def _pairs(self) -> dict[tuple[str, str], float]:
        return {(a, b): t for a, b, t in self.between}

    def time(self, origin: str | None, dest: str | None) -> float:
        """Seconds from `origin` (None: the agent's start) to `dest`; unknown pairs are 0."""
        if dest is None:
            return 0.0
        if origin is None:
            return self.from_start.get(dest, 0.0)
        if origin == dest:
            return 0.0
        return self._pairs.get((origin, dest), 0.0)


class RunningTask(Frozen):
    """A started task: `remaining` seconds to its end. `released`: its agent has left it
    running on its own (an unattended process) and is free; its resources stay held."""

    task: str
    agent: str
    remaining: float = Field(ge=0)
    released: bool = False

    @model_validator(mode="after")
    def _sane(self) -> RunningTask:
        check_seconds(self.remaining, f"running task {self.task!r}: remaining time")
        return self


class PlannedTask(Frozen):
    """Where the previous plan had a task: its agent and start (seconds)."""

    task: str
    agent: str
    start: float


class Stability(Frozen):
    """A re-plan's wish to change little for the people (CP-SAT honours it; others ignore it).

    After the best makespan M, allow M + min(`tolerance` x (M - now), `tolerance_seconds`)
    and, within that, keep each person's tasks on the agents of `previous`, their next
    task first and at its start, and their order; then balance and switches as usual.
    """

    previous: tuple[PlannedTask, ...]
    people: tuple[str, ...]
    tolerance: float = Field(0.02, ge=0)
    tolerance_seconds: float = Field(3.0, ge=0)


class Problem(Frozen):
    """Everything a scheduler needs, nothing more."""

    agents: tuple[ProblemAgent, ...] = Field(min_length=1)
    tasks: tuple[ProblemTask, ...]
    deps: tuple[tuple[str, str], ...] = ()
    travel: dict[str, AgentTravel] = {}
    available_from: dict[str, float | None] = Field(
        {}, description="seconds; null means the agent is never available"
    )
    now: float = Field(0.0, ge=0)
    done: tuple[str, ...] = ()
    running: tuple[RunningTask, ...] = ()
    stability: Stability | None = None

    @model_validator(mode="after")
    def _sizes_and_times(self) -> Problem:
        for what, items, name in (("tasks", self.tasks, "max_tasks"), ("agents", self.agents, "max_agents")):
            if len(items) > (most := limit(name)):
                raise ValueError(
                    f"the problem has {len(items)} {what}, over the limit of {most}; "
                    f"split it or raise {env_name(name)}"
                )
        check_seconds(self.now, "now")
        for agent, seconds in self.available_from.items():
            if seconds is not None:
                check_seconds(seconds, f"available_from of agent {agent!r}")
        return self

    @model_validator(mode="after")
    def _consistent(self) -> Problem:
        agent_ids = [a.id for a in self.agents]
        if (dup_agent := first_duplicate(agent_ids)) is not None:
            raise ValueError(f"agent id {dup_agent!r} appears twice; give each agent its own id")
        task_ids = [t.id for t in self.tasks]
        seen = set(task_ids)
        if (dup := first_duplicate(task_ids)) is not None:
            raise ValueError(f"task id {dup!r} appears twice")
        for task in self.tasks:
            for agent in task.duration:
                if agent not in agent_ids:
                    raise ValueError(
                        f"task {task.id!r} has a duration for unknown agent {agent!r}; "
                        f"agents: {', '.join(agent_ids)}"
                    )
        for a, b in self.deps:
            for end in (a, b):
                if end not in seen:
                    raise ValueError(
                        f"dependency [{a!r}, {b!r}] names unknown task {end!r}; "
                        f"known: {closest_names(end, task_ids)}"
                    )
        cycle = find_cycle(task_ids, self.deps)
        if cycle:
            raise ValueError("dependencies form a cycle: " + " -> ".join([*cycle, cycle[0]]))
        for key in (*self.travel, *self.available_from):
            if key not in agent_ids:
                raise ValueError(
                    f"unknown agent {key!r} in travel/available_from; agents: {', '.join(agent_ids)}"
                )
        for tid in self.done:
            if tid not in seen:
                raise ValueError(f"done task {tid!r} is not a task of the problem")
        done = set(self.done)
        for a, b in self.deps:
            if b in done and a not in done:
                raise ValueError(f"task {b!r} is done but its predecessor {a!r} is not")
        for run in self.running:
            if run.task not in seen or run.task in done:
                raise ValueError(f"running task {run.task!r} is unknown or already done")
            if run.agent not in self.task(run.task).duration:
                raise ValueError(f"running task {run.task!r} is on {run.agent!r}, who cannot do it")
            for a, b in self.deps:
                if b == run.task and a not in done:
                    raise ValueError(f"task {run.task!r} is running before its predecessor {a!r} is done")
        if (busy := first_duplicate([r.agent for r in self.running if not r.released])) is not None:
            raise ValueError(f"agent {busy!r} has two running tasks; an agent runs one task at a time")
        return self

    @cached_property
    def _task_by_id(self) -> dict[str, ProblemTask]:
        return {t.id: t for t in self.tasks}

    def task(self, task_id: str) -> ProblemTask:
        return self._task_by_id[task_id]

    def find_task(self, task_id: str) -> ProblemTask | None:
        """The task with this id, or None when the problem has none."""
        return self._task_by_id.get(task_id)

    def agent_ids(self) -> list[str]:
        return [a.id for a in self.agents]

    def kind_of(self, agent_id: str) -> AgentKind:
        return next(a.kind for a in self.agents if a.id == agent_id)

    def open_tasks(self) -> list[ProblemTask]:
        """Tasks still to schedule: not done (running ones included)."""
        done = set(self.done)
        return [t for t in self.tasks if t.id not in done]

    def open_deps(self) -> list[tuple[str, str]]:
        done = set(self.done)
        return [(a, b) for a, b in self.deps if a not in done and b not in done]

    def open_dag(self) -> Dag:
        """A new `Dag` of the open tasks (in the problem's order) and the dependencies among them."""
        return Dag((t.id for t in self.open_tasks()), self.open_deps())

    def open_graph(self) -> nx.DiGraph:
        """`open_dag` as a networkx DiGraph (networkx is imported on first use)."""
        import networkx as nx

        g = nx.DiGraph()
        g.add_nodes_from(t.id for t in self.open_tasks())
        g.add_edges_from(self.open_deps())
        return g

    def travel_time(self, agent: str, origin: str | None, dest: str | None) -> float:
        table = self.travel.get(agent)
        return 0.0 if table is None else table.time(origin, dest)

    def has_travel(self, agent: str) -> bool:
        table = self.travel.get(agent)
        return table is not None and (bool(table.between) or any(table.from_start.values()))

    def ready_time(self, agent: str) -> float | None:
        """When the agent can start working: max(now, available_from); None if never."""
        if agent in self.available_from and self.available_from[agent] is None:
            return None
        return max(self.now, self.available_from.get(agent) or 0.0)

    def find_running(self, task_id: str) -> RunningTask | None:
        """The running task `task_id`, or None when it is not running."""
        return self._running_by_task.get(task_id)

    @cached_property
    def _running_by_task(self) -> dict[str, RunningTask]:
        return {r.task: r for r in self.running}

    def running_on(self, agent: str) -> RunningTask | None:
        """The running task that holds `agent` (a released process does not)."""
        return next((r for r in self.running if r.agent == agent and not r.released), None)

    def released_at(self, task: str, agent: str, start: float) -> float:
        """When `agent`, doing `task` from `start`, is free again (attended part over)."""
        run = self.find_running(task)
        if run is not None:
            attended = 0.0 if run.released else max(0.0, run.remaining - self.task(task).unattended)
            return self.now + attended
        return start + self.task(task).attended(agent)

    def free_of(self, entry: Entry) -> float:
        """When `entry`'s agent is free of it: after its attended part (for a process the
        agent has left running, now), never before the entry starts nor after it ends.

        Within `FREE_TOLERANCE` of the end is the end: start + attended of a task with
        nothing unattended falls 1e-15 s short of the end in floating point, and every
        reader (the table's "free at", the Gantt's "(unattended)") tests `free < end`."""
        free = min(entry.end, max(entry.start, self.released_at(entry.task, entry.agent, entry.start)))
        return entry.end if entry.end - free <= FREE_TOLERANCE else free

    def to_json(self) -> str:
        return self.model_dump_json(indent=2, exclude_defaults=True)


#: Seconds below which a task's agent being free before its end is float rounding, not
#: a process left running (schedules print times to 0.01 s and store them to 0.001 s).
FREE_TOLERANCE = 1e-6


def load_problem(path: str | Path) -> Problem:
    """Read a Problem file; every error names the offending item."""
    data = read_data_file(path)
    if not isinstance(data, dict):
        raise ProblemError(f"{path}: a problem file must hold a JSON object")
    tasks = data.get("tasks")
    if "agents" not in data and isinstance(tasks, list) and tasks and all(isinstance(t, str) for t in tasks):
        raise ProblemError(
            f"{path} is a task graph (task names and dependencies), not a problem (agents and "
            f"durations): plan it with `heron plan --graph {path}`"
        )
    try:
        return Problem.model_validate(data)
    except ValidationError as exc:
        raise ProblemError(format_validation_error(exc, f"invalid problem {path}")) from None


Status = Literal["OPTIMAL", "FEASIBLE", "INFEASIBLE", "UNKNOWN"]


class Entry(Frozen):
    """One task on one agent. `travel` is the moving just before `start`."""

    task: str
    agent: str
    start: float
    end: float
    travel: float = 0.0


class Schedule(Frozen):
    """A scheduler's answer; INFEASIBLE and UNKNOWN schedules carry a `reason`."""

    status: Status
    makespan: float | None = Field(None, ge=0)
    lower_bound: float | None = Field(None, ge=0)
    solve_seconds: float = Field(0.0, ge=0)
    solver: str
    entries: tuple[Entry, ...] = ()
    reason: str | None = None

    @property
    def has_solution(self) -> bool:
        return self.status in ("OPTIMAL", "FEASIBLE")

    @property
    def gap(self) -> float | None:
        """Relative gap between makespan and lower bound (0 when proven optimal)."""
        if self.makespan is None or self.lower_bound is None or self.makespan <= 0:
            return None
        return max(0.0, (self.makespan - self.lower_bound) / self.makespan)

    def by_agent(self) -> dict[str, list[Entry]]:
        out: dict[str, list[Entry]] = {}
        for e in sorted(self.entries, key=lambda e: (e.start, e.task)):
            out.setdefault(e.agent, []).append(e)
        return out

    def entry(self, task: str) -> Entry:
        return next(e for e in self.entries if e.task == task)

    def to_dict(self) -> dict[str, Any]:
        data = self.model_dump(exclude_none=True)
        data["entries"] = [e.model_dump() for e in sorted(self.entries, key=lambda e: (e.start, e.task))]
        return data

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


def dispatch_order(problem: Problem, entries: Iterable[Entry]) -> list[Entry]:
    """`entries` in the order their agents take them up: running tasks first, then by
    start, then by when the agent is free again, ties in the order of the dependencies.

    Tasks that take no time (or none of their agent's time) can start together on one
    agent, even in a chain (z -> a, both 0 s, then b): by start alone, or by start and
    task id, a would come before z. This is a topological order of the dependencies
    among `entries` (Kahn's, taking the smallest key first; the problem's task order
    breaks the last ties), so an order built from it never has a cycle, and for a valid
    schedule it is sorted by start.
    """
    entries = list(entries)
    running = {r.task for r in problem.running}
    position = {t.id: i for i, t in enumerate(problem.tasks)}
    by_task = {e.task: e for e in entries}

    def key(e: Entry) -> tuple[bool, float, float, int]:
        free = problem.released_at(e.task, e.agent, e.start) if e.task in position else e.end
        return (e.task not in running, round(e.start, 6), round(free, 6), position.get(e.task, -1))

    order = sorted(entries, key=key)  # for a valid schedule already a topological order
    at = {e.task: i for i, e in enumerate(order)}
    if all(at[a] < at[b] for a, b in problem.deps if a in at and b in at):
        return order  # what Kahn's below would give, in a third of the time
    preds: dict[str, int] = dict.fromkeys(by_task, 0)
    succs: dict[str, list[str]] = {t: [] for t in by_task}
    for a, b in problem.deps:
        if a in by_task and b in by_task:
            preds[b] += 1
            succs[a].append(b)
    heap = [(key(by_task[t]), n, t) for n, t in enumerate(by_task) if preds[t] == 0]
    heapq.heapify(heap)
    out: list[Entry] = []
    while heap:
        tid = heapq.heappop(heap)[2]
        out.append(by_task[tid])
        for s in succs[tid]:
            preds[s] -= 1
            if preds[s] == 0:
                heapq.heappush(heap, (key(by_task[s]), len(out), s))
    return out


def agent_sequences(
    problem: Problem, entries: Iterable[Entry], recorded: bool = True
) -> dict[str, list[Entry]]:
    """Each agent's entries in an order it can take them up in (released processes left out).

    By `dispatch_order`, except where tasks start together on one agent: the schedule
    does not say in which order the agent does them, and travel may allow only some
    orders (a robot that drives 0.1 s to P0 for an instant task there, then does one
    with no place: the drive comes first). Such ties are then ordered by a search for an
    order that breaks no rule of `_sequence_rules` with the entries' travel (`recorded`),
    or with the travel the order needs (`recorded=False`, for filling the travel in);
    dependencies between tied tasks (also through other agents) keep their order.
    Found none (in `SEARCH_STEPS` x tasks): the dispatch order, whose faults the
    validator then names.
    """
    released = {r.task for r in problem.running if r.released}
    out: dict[str, list[Entry]] = {}
    for e in dispatch_order(problem, entries):
        if e.task not in released:
            out.setdefault(e.agent, []).append(e)
    closure: dict[str, set[str]] | None = None
    for agent, seq in out.items():
        if not _has_ties(seq) or _fits_all(problem, agent, seq, recorded):
            continue
        if closure is None:
            closure = problem.open_dag().descendants()
        found = _search_ties(problem, agent, seq, recorded, closure)
        if found is not None:
            out[agent] = found
    return out


#: Steps of the search for an order of tied tasks, per task of the agent.
SEARCH_STEPS = 20

_State = tuple[str | None, float | None]  # the agent's location and when it is free


def _step(problem: Problem, agent: str, state: _State, e: Entry, recorded: bool) -> _State | None:
    """The agent's state after `e`, or None when `e` breaks a sequence rule after `state`."""
    tol = TIME_TOLERANCE
    task = problem.task(e.task)
    if problem.find_running(e.task) is None:
        need = problem.travel_time(agent, state[0], task.start_location)
        travel = e.travel if recorded else need
        if travel + tol < need or (state[1] is not None and state[1] + travel > e.start + tol):
            return None
        ready = problem.ready_time(agent)
        if ready is not None and e.start - travel < ready - tol:
            return None
    return task.end_location, problem.released_at(e.task, agent, e.start)


def _has_ties(seq: list[Entry]) -> bool:
    """Whether two of an agent's entries start together (only then is there an order to find)."""
    return any(round(a.start, 6) == round(b.start, 6) for a, b in itertools.pairwise(seq))


def _fits_all(problem: Problem, agent: str, seq: list[Entry], recorded: bool) -> bool:
    state: _State | None = (None, None)
    for e in seq:
        if state is None:
            return False
        state = _step(problem, agent, state, e, recorded)
    return state is not None


def _search_ties(
    problem: Problem, agent: str, seq: list[Entry], recorded: bool, closure: dict[str, set[str]]
) -> list[Entry] | None:
    """An order of `seq` (sorted by start) that breaks no sequence rule, reordering only
    entries with equal starts (depth-first, the given order first, across the groups)."""
    groups: list[list[Entry]] = []
    for e in seq:
        running = problem.find_running(e.task) is not None
        if groups and not running and round(groups[-1][0].start, 6) == round(e.start, 6):
            groups[-1].append(e)
        else:
            groups.append([e])
    steps = [SEARCH_STEPS * len(seq)]

    def orders(group: list[Entry], state: _State) -> Iterator[tuple[list[Entry], _State]]:
        if not group:
            yield [], state
            return
        for i, e in enumerate(group):
            if steps[0] <= 0:
                return
            steps[0] -= 1
            rest = group[:i] + group[i + 1 :]
            if any(e.task in closure.get(o.task, ()) for o in rest):  # a tied predecessor first
                continue
            after = _step(problem, agent, state, e, recorded)
            if after is not None:
                for tail, end in orders(rest, after):
                    yield [e, *tail], end

    chosen: list[list[Entry]] = []
    stack = [orders(groups[0], (None, None))]
    while stack:
        found = next(stack[-1], None)
        if found is None:
            stack.pop()
            continue
        del chosen[len(stack) - 1 :]
        chosen.append(found[0])
        if len(stack) == len(groups):
            return [e for group in chosen for e in group]
        stack.append(orders(groups[len(stack)], found[1]))
    return None


def schedule_violations(problem: Problem, schedule: Schedule) -> list[str]:
    """Every rule of `problem` that `schedule` breaks, as readable sentences."""
    if not schedule.has_solution:
        return []
    out = _coverage(problem, schedule)
    open_ids = {t.id for t in problem.open_tasks()}
    entries = {e.task: e for e in schedule.entries if e.task in open_ids}
    out += _entry_rules(problem, entries)
    for a, b in problem.open_deps():
        if a in entries and b in entries and entries[a].end > entries[b].start + TIME_TOLERANCE:
            out.append(
                f"dependency {a!r} -> {b!r} broken: {a} ends at {entries[a].end:.3f} s, "
                f"{b} starts at {entries[b].start:.3f} s"
            )
    for agent, mine in agent_sequences(problem, entries.values()).items():
        out += _sequence_rules(problem, agent, mine)
    out += _resource_rules(problem, entries)
    if entries:
        latest = max(e.end for e in entries.values())
        if schedule.makespan is None or abs(schedule.makespan - latest) > TIME_TOLERANCE:
            out.append(f"makespan {schedule.makespan} is not the latest end {latest:.3f}")
    return out


def _coverage(problem: Problem, schedule: Schedule) -> list[str]:
    """Every open task exactly once, nothing else."""
    open_ids = {t.id for t in problem.open_tasks()}
    counts: dict[str, int] = {}
    for e in schedule.entries:
        counts[e.task] = counts.get(e.task, 0) + 1
    out = [
        f"task {tid!r} is scheduled {counts.get(tid, 0)} times (must be once)"
        for tid in sorted(open_ids)
        if counts.get(tid, 0) != 1
    ]
    extra = sorted(set(counts) - open_ids)
    return out + [f"task {tid!r} is not an open task of the problem" for tid in extra]


def _entry_rules(problem: Problem, entries: dict[str, Entry]) -> list[str]:
    """Each entry on its own: a capable, available agent, the right duration, running tasks kept."""
    tol, out = TIME_TOLERANCE, []
    running = {r.task: r for r in problem.running}
    for e in entries.values():
        task = problem.task(e.task)
        if e.agent not in task.duration:
            out.append(f"task {e.task!r} is on {e.agent!r}, who cannot do it")
            continue
        want = running[e.task].remaining if e.task in running else task.duration[e.agent]
        if abs((e.end - e.start) - want) > tol + 1e-6 * want:
            out.append(f"task {e.task!r} lasts {e.end - e.start:.3f} s on {e.agent!r}, not {want:.3f} s")
        if e.travel < -tol:
            out.append(f"task {e.task!r} has negative travel {e.travel}")
        if e.task in running:
            run = running[e.task]
            if e.agent != run.agent or abs(e.start - problem.now) > tol:
                out.append(f"running task {e.task!r} must stay on {run.agent!r} from now={problem.now}")
        ready = problem.ready_time(e.agent)
        if ready is None:
            out.append(f"task {e.task!r} is on {e.agent!r}, who is never available")
        elif e.task not in running and e.start - e.travel < ready - tol:
            out.append(
                f"task {e.task!r} starts (with travel) at {e.start - e.travel:.3f} s, before "
                f"{e.agent!r} is available at {ready:.3f} s"
            )
    return out


def _sequence_rules(problem: Problem, agent: str, seq: list[Entry]) -> list[str]:
    """One agent's tasks in time order: its running task first, no overlap, travel between."""
    tol, out = TIME_TOLERANCE, []
    running = {r.task for r in problem.running}
    current = problem.running_on(agent)
    if current is not None and (not seq or seq[0].task != current.task):
        out.append(f"{agent!r} must continue its running task {current.task!r} first")
    prev_loc: str | None = None
    prev_end: float | None = None
    for e in seq:
        task = problem.task(e.task)
        need = problem.travel_time(agent, prev_loc, task.start_location)
        if e.task not in running and e.travel + tol < need:
            out.append(
                f"{agent!r} needs {need:.3f} s to reach {e.task!r} but the schedule allows {e.travel:.3f} s"
            )
        if prev_end is not None and prev_end + e.travel > e.start + tol:
            out.append(
                f"{agent!r}: {e.task!r} starts at {e.start:.3f} s, before the previous task "
                f"ends ({prev_end:.3f} s) plus travel ({e.travel:.3f} s)"
            )
        prev_loc, prev_end = task.end_location, problem.released_at(e.task, agent, e.start)
    return out


def _resource_rules(problem: Problem, entries: dict[str, Entry]) -> list[str]:
    """No two tasks hold one unary resource at once."""
    holders: dict[str, list[Entry]] = {}
    for e in entries.values():
        for res in problem.task(e.task).resources:
            holders.setdefault(res, []).append(e)
    out = []
    for res, seq in holders.items():
        # an instant task before one that starts with it, but after a running one (begun before now)
        seq.sort(key=lambda e: (problem.find_running(e.task) is None, e.start, e.end))
        for p, n in itertools.pairwise(seq):
            if p.end > n.start + TIME_TOLERANCE:
                out.append(f"resource {res!r} is used by {p.task!r} and {n.task!r} at once")
    return out


def check_schedule(problem: Problem, schedule: Schedule) -> Schedule:
    """Raise `ScheduleError` naming the first broken rules; return the schedule otherwise."""
    problems = schedule_violations(problem, schedule)
    if problems:
        more = f" (+{len(problems) - 3} more)" if len(problems) > 3 else ""
        raise ScheduleError(f"{schedule.solver} schedule is invalid: " + "; ".join(problems[:3]) + more)
    return schedule
