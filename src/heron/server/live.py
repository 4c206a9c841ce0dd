"""A live Session: wall-clock time, a person's events from the browser, a robot executor.

The robot side runs in the server behind `heron.executors.RobotExecutor`, which a real
robot bridge implements: `execute(agent, task, locations, seconds)` returns an
`ExecutionResult` when the robot has done the task or failed it (the Session then
re-plans the task onto another agent, or stops with the reason). `SimulatedRobot`
just waits, sped up by `speed`; `heron serve --robot module:Class` plugs in another.

Responsiveness: the Session runs with `deferred` re-plans. An event is applied on the
event loop at once (the plan is re-timed to the clock) and answered with that re-timed
plan, which is consistent with the clock and the event; the re-plan it asks for is
solved in a worker process (`Solvers`, sized to the cores, at a lower CPU priority than
the server) and reaches the page by its stream (or `apply(wait=True)`). Each session has
at most one solve in flight; events that arrive meanwhile queue their re-plan, and a
result solved for a state that a newer re-plan request has overtaken is dropped (newest
state wins). Reads are answered from the last snapshot of the state, serialised once per
change; the server's tick keeps it consistent with the clock (no work per read).

Nothing heavy runs in the server's interpreter, not even in a thread (a thread holding
the interpreter stalls the event loop as surely): a new session is decomposed, estimated
and planned in a solver worker (`make_session`), and what an instruction or a 'drop'
answer changes is worked out in a planner worker before the event is stored
(`work_out_change`, on the session without its history); the session then applies it as
a look-up (`Session.expect`). Without workers (`workers=0`) both run in a thread.
"""

from __future__ import annotations

import asyncio
import contextlib
import copy
import functools
import json
import logging
import time
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from dataclasses import InitVar, dataclass, field

from pydantic_core import to_json

from heron.agents import Team, default_team
from heron.api import decompose, resolve_scene
from heron.decompose.recipes import for_console, missing_part, parse_goal, recipes
from heron.errors import HeronError, SessionError
from heron.events import Answered, Done, Event, EventError, InputEvent, StepReplan, Utterance, parse_input
from heron.executors import ExecutionResult, RobotExecutor
from heron.executors.simulated import SimulatedRobot
from heron.grounding import ground_graph
from heron.problem import Entry, Schedule
from heron.server.decompositions import Remembered, decomposition_key, known, remember
from heron.server.scenes import console_scene
from heron.server.snapshots import restore, snapshot_bytes, snapshot_interval
from heron.server.store import EventStore
from heron.server.workers import Solvers, Timed
from heron.session import CALLED_OFF_WHY, GoalChange, Session, SessionConfig
from heron.tasks import SubTask, TaskGraph

log = logging.getLogger(__name__)
MAX_UTTERANCE = 300
#: A person watches the console's plan, so its re-plans keep their tasks, order and next
#: start in place when that costs little (`stability`, as method `heron-stable`): without
#: it, re-plans with nothing new moved the salad's puts between the person and the robot
#: and back, one re-plan after the other.
LIVE_CONFIG = SessionConfig(
    time_limit=0.2, replan_on=("performance", "pause", "resume", "goal_change", "decline"), stability=True
)
#: Events the person makes about themselves (the server adds their agent id).
PERSONAL = ("task_started", "task_done", "pause", "resume", "task_declined", "task_undeclined")


__all__ = ["LiveSession", "Rejected", "RobotExecutor", "SimulatedRobot", "Solvers"]


class Rejected(HeronError):
    """A request that would break the session; `status` is the HTTP code to answer with."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status


def new_session(spec: dict) -> Session:
    """The console session `spec` asks for, as created: decomposed, estimated, first plan."""
    scene = console_scene(spec["scene"], spec["goal"])
    graph = decompose(spec["goal"], scene)
    team = Team.model_validate(spec["team"]) if spec.get("team") else default_team()
    return Session(scene=scene, team=team, graph=graph, config=LIVE_CONFIG)


def build_session(spec: dict) -> Session | str:
    """In a worker: `new_session(spec)`, or why it cannot be made (the HeronError's message:
    an exception class with arguments of its own may not cross back to the server)."""
    try:
        return new_session(spec)
    except HeronError as exc:
        return str(exc)


def work_out_change(
    session: Session, event: Utterance | Answered, decomposed: TaskGraph | None = None
) -> tuple[GoalChange | str, TaskGraph | None]:
    """In a worker: what an instruction or a 'drop' answer changes (`Session.work_out`, on
    `session.without_history()`), or why it cannot be done; and the instruction's own
    decomposition when it was made here, for the server to keep (`decompositions`).
    `decomposed` is the one the server kept for this instruction, kitchen and goal.
    Decomposing, planning and estimating are Python that would otherwise hold the server's
    interpreter for tens of milliseconds, up to a second when the task planner runs."""
    view = copy.copy(session)  # the decomposer is swapped on this copy only
    remembered = None
    if isinstance(event, Utterance):
        remembered = Remembered(session.decomposer, session.scene, event.text, session.graph.goal, decomposed)
        view.decomposer = remembered
    try:
        if isinstance(event, Utterance):
            parse_goal(event.text, session.graph.goal)
        return view.work_out(event), remembered.made if remembered is not None else None
    except HeronError as exc:
        return str(exc), None


async def make_session(spec: dict, solvers: Solvers | None) -> Session:
    """`new_session(spec)` in a solver worker (in a thread without workers); Rejected 422
    when it cannot be made, 503 when the worker died (nothing is stored before it is made)."""
    try:
        if solvers is None:
            made = await asyncio.to_thread(build_session, spec)
        else:
            async with solvers.turn("session"):  # re-plans of running sessions do not queue behind it
                made = await solvers.run(build_session, spec)
    except BrokenProcessPool:
        why = "a solver worker process died twice building the session; nothing was stored, create it again"
        raise Rejected(503, why) from None
    if isinstance(made, str):
        raise Rejected(422, for_console(made))
    return made


def _parsed(event: dict) -> InputEvent:
    """The typed input event; Rejected 422 naming what is wrong with it."""
    try:
        return parse_input(event)
    except EventError as exc:
        raise Rejected(422, str(exc)) from None


def _crashed(solver: str, exc: Exception) -> Timed[Schedule]:
    """What a solve that raised leaves the session: no plan, with the reason (never executed)."""
    return Timed(Schedule(status="UNKNOWN", solver=solver, reason=f"solver crashed: {exc}"), 0.0, 0.0)


def _settle(fut: asyncio.Future) -> None:
    if not fut.done():
        fut.set_result(None)


def clock_text(seconds: float) -> str:
    """Session seconds as m:ss (what the page shows on its time axis)."""
    whole = max(0, round(seconds))
    return f"{whole // 60}:{whole % 60:02d}"


def describe_changes(seen: Schedule, new: Schedule, human: str, started: set[str]) -> list[str]:
    """What a re-plan changed, in plain words, for the person who sees the console.

    `seen` is the plan they were looking at (re-timed to the clock), `new` the re-plan;
    tasks in `started` are done or under way and are not reported. Empty: nothing
    changed for the person (the console then says nothing).
    """
    before = {e.task: e for e in seen.entries if e.task not in started}
    after = {e.task: e for e in new.entries if e.task not in started}
    who = {human: "you"}
    lines = [f"{t} removed" for t in before if t not in after]
    lines += [
        f"{t} added ({who.get(after[t].agent, 'the ' + after[t].agent)})" for t in after if t not in before
    ]
    for t, e in after.items():
        if t in before and before[t].agent != e.agent:
            lines.append(f"{t} moved to {who.get(e.agent, 'the ' + e.agent)}")

    def first(schedule: dict[str, Entry]) -> Entry | None:
        mine = sorted((e for e in schedule.values() if e.agent == human), key=lambda e: (e.start, e.task))
        return mine[0] if mine else None

    old, nxt = first(before), first(after)
    if nxt is not None and (old is None or old.task != nxt.task):
        lines.append(f"your next task is now {nxt.task}, at {clock_text(nxt.start)}")
    elif nxt is not None and old is not None and abs(nxt.start - old.start) >= 1.0:
        lines.append(f"your next task now starts at {clock_text(nxt.start)}")
    elif nxt is None and old is not None:
        lines.append("nothing left for you to do")
    return lines


@functools.lru_cache(maxsize=64)
def scene_dishes(scene_name: str) -> list[dict]:
    """Each recipe's dish, and whether `scene_name` can make it, found by decomposing it.

    Asking the decomposer itself (not a copy of its rules) keeps the list true to what a
    session will accept: `goal` is a phrase it plans, `scene` the kitchen to start it in
    (`FloorPlanN+standins` for a dish whose missing ingredients stand-ins supply, with
    `standins` saying which); `reason` says why a dish cannot be made there at all.
    """
    scene = resolve_scene(scene_name, paths=False)  # a name from a URL: never a file path
    out = []
    for dish, recipe in sorted(recipes().items()):
        names = [str(n) for n in recipe.get("names", [dish])] or [dish]
        names = [n for n in names if not n.endswith("ing")] or names  # "make cake", not "make baking"
        entry: dict = {"dish": dish, "supported": False, "goal": f"make {names[0]}"}
        for name in names[:2]:
            try:
                decompose(f"make {name}", scene)
            except HeronError as exc:
                entry.setdefault("reason", str(exc))
                continue
            entry.update(supported=True, goal=f"make {name}", scene=scene_name)
            entry.pop("reason", None)
            break
        if not entry["supported"] and (head := missing_part(entry["reason"])) is not None:
            del entry["reason"]
            entry.update(_with_standins(scene_name, head, entry["goal"]))
        out.append(entry)
    return out


def _with_standins(scene_name: str, head: str, goal: str) -> dict:
    """Where `goal` is made with stand-ins for what `head` says is missing, or why not."""
    variant = f"{scene_name}+standins"
    try:
        decompose(goal, resolve_scene(variant, goal=goal, paths=False))
    except HeronError as exc:
        return {"reason": f"{head}; with them: {exc}"}
    return {"supported": True, "scene": variant, "standins": head}


@dataclass
class LiveSession:
    id: str
    spec: dict
    created: float
    store: EventStore
    speed: float = 1.0
    executor: RobotExecutor | None = None
    solvers: Solvers | None = None
    #: A worker of its own for the task planner's runs of goal changes (never behind solves).
    planners: Solvers | None = None
    session: Session = field(init=False)
    version: int = 0
    #: Events of this session in the store, and how many the latest snapshot covers.
    logged: int = 0
    snapshot_at: int = 0
    #: Applied events (input and re-timing) and the count the installed plan was solved for.
    gen: int = 0
    planned_gen: int = 0
    #: The state as JSON without `now`, made at the first read after a change (None: not yet).
    _snapshot: bytes | None = None
    #: `_logged_state()` and the (version, event count) it was made for.
    _logged: tuple[tuple[int, int], dict] | None = None
    _snapshot_now: float = 0.0
    #: Counts every change the page draws: `version`'s and the plan's re-timing to the clock.
    stamp: int = 0
    #: Plain-words summary of each re-plan solved live (what the page reads out).
    changes: list[dict] = field(default_factory=list)
    _waiters: list[asyncio.Future] = field(default_factory=list)
    _watchers: list[asyncio.Future] = field(default_factory=list)
    _robot_task: asyncio.Task | None = None
    _solving: asyncio.Task | None = None
    #: When each pending re-plan was asked for (`time.perf_counter()`, in `session.pending`'s order).
    _asked: list[float] = field(default_factory=list)
    #: Seconds the latest installed re-plan spent on its way (`_solve_loop`), for the state.
    solve_timing: dict | None = None
    _background: set[asyncio.Task] = field(default_factory=set)
    #: The executor's run of each robot's task: cancelled when a goal change calls it off.
    _executing: dict[str, asyncio.Task] = field(default_factory=dict)
    lock: asyncio.Lock = field(default_factory=asyncio.Lock)
    #: A new session made elsewhere (`make_session`, in a worker): nothing is stored for it yet.
    made: InitVar[Session | None] = None

    def __post_init__(self, made: Session | None) -> None:
        self.executor = self.executor or SimulatedRobot(self.speed)
        deferred = self.solvers is not None  # with workers: re-plans (replays too) solved off the loop
        if made is not None:
            self.session = made
            made.deferred = deferred
        else:  # after a restart: the latest snapshot and the acknowledged events after it
            fresh = functools.partial(new_session, self.spec)
            self.session, self.logged, self.snapshot_at = restore(self.store, self.id, fresh, deferred)
        self.version = len(self.session.events)
        self._refresh()

    def snapshot_if_due(self) -> bool:
        """Store a snapshot when enough events came since the last one and nothing is in
        flight (no event being applied, no re-plan pending or solving); True if it did."""
        if self.logged - self.snapshot_at < snapshot_interval(self.logged) or self.lock.locked():
            return False
        if self._solving is not None or self.session.pending:
            return False
        self.store.save_snapshot(self.id, self.logged, snapshot_bytes(self.session))
        self.snapshot_at = self.logged
        return True

    # ------------------------------------------------------------ time and state
    def clock(self) -> float:
        return max(self.session.now, (time.time() - self.created) * self.speed)

    def human(self) -> str:
        return next(a.id for a in self.session.team.agents if a.kind == "human")

    def _state(self) -> dict:
        """Everything the page shows, except `now` (added at read time)."""
        s = self.session
        h = self.human()
        running = {a: {"task": e.task, "start": e.start, "planned": e.planned} for a, e in s.running.items()}
        queue = s.remaining_for(h)
        waits = s.why_not_ready(queue[0]) if queue else None
        return {
            "id": self.id,
            "goal": s.goal_text(),  # the goal now (a goal change changes it)
            "first_goal": self.spec["goal"],
            "scene": self.spec["scene"] if isinstance(self.spec["scene"], str) else s.scene.name,
            "version": self.version,
            "speed": self.speed,
            "finished": s.finished(),
            "stopped": s.stopped,
            "replanning": bool(s.pending),
            "schedule": s.schedule.to_dict(),
            "done": [
                {"task": e.task, "agent": e.agent, "start": e.start, "end": e.end, "released": e.released}
                for e in s.done.values()
            ],
            "running": running,
            "processes": [  # left running on their own (a pot boiling): they end by themselves
                {"task": e.task, "agent": e.agent, "start": e.start, "released": e.released}
                for e in s.processes.values()
            ],
            "agents": [{"id": a.id, "kind": a.kind} for a in s.team.agents],
            "human": {
                "id": h,
                "current": running.get(h, {}).get("task"),
                "next": queue[0] if queue else None,
                "next_start": s.planned_start(queue[0]) if queue else None,
                "next_ready": bool(queue) and waits is None and not s.paused_until.get(h),
                "next_waits": waits,
                "queue": queue,
                "paused_until": s.paused_until.get(h),
                "declined": sorted(s.declined.get(h, set())),
            },
            "questions": [q.model_dump() for q in s.questions.values()],
            "replans": [{"time": r.time, "trigger": r.trigger, "count": r.count} for r in s.replans],
            "changes": self.changes[-20:],
            "solve_timing": self.solve_timing,
            "tasks": s.graph.ids(),
            **self._logged_state(),
        }

    def _unattended(self) -> dict[str, dict]:
        """The tasks that end in a process running on its own (the coffee machine brewing):
        its seconds and the appliance, so the Gantt draws it apart from its agent's work."""
        s = self.session
        ids = set(s.graph.ids())
        return {
            t.id: {"seconds": t.unattended, "appliance": s.graph.get(t.id).obj}
            for t in s.problem.tasks
            if t.unattended > 0 and t.id in ids
        }

    def _logged_state(self) -> dict:
        """The parts of the state only an applied event changes (the results, the
        instructions said): made once per version and event count, not again at each
        re-timing to the clock (`results()` took half of a late session's state)."""
        s = self.session
        key = (self.version, len(s.events))
        if self._logged is None or self._logged[0] != key:
            utterances = [{"t": e.t, "text": e.text} for e in s.events if isinstance(e, Utterance)]
            made = {"utterances": utterances, "results": s.results(), "unattended": self._unattended()}
            self._logged = (key, made)
        return self._logged[1]

    def _refresh(self) -> None:
        """The state changed: its JSON is made again when it is next read (a session re-timed
        on every tick is serialised as often as it is read, not once per tick)."""
        self._snapshot = None

    def state_json(self) -> bytes:
        """The state as JSON with the `now` it is consistent with: the last change or tick
        (the server ticks every session a few times a second; the page moves its "now" line
        in between). Made once per change (by pydantic-core's serialiser: the same JSON as
        `json.dumps` without spaces, in a fifth of its time); a read joins two byte strings."""
        if self._snapshot is None:
            self._snapshot = to_json(self._state())[1:]
            self._snapshot_now = self.session.now
        return b'{"now": %s, %s' % (json.dumps(round(self._snapshot_now, 3)).encode(), self._snapshot)

    def snapshot(self) -> str:
        """`state_json()` as text."""
        return self.state_json().decode()

    def state(self) -> dict:
        return json.loads(self.snapshot())

    def tick(self, t: float | None = None) -> bool:
        """Let session time pass to `t` (default: now): re-time the plan, persist what that
        reported, re-plan if due. False when the session is busy with an event."""
        s = self.session
        if self.lock.locked():
            return False
        if s.finished():
            return True
        t = self.clock() if t is None else t
        before = (s.schedule, len(s.events))
        produced: list = [*self._end_processes(t), *s.advance(t)]
        if s.stalled():  # nobody can move: re-plan from here (the re-plan stops the session if that fails)
            stall = StepReplan(t=s.now, reason="stalled")
            s.apply(stall)
            produced.append(stall)
        for event in produced:  # written behind the loop's back, before any later event
            self._store(event)
        if produced:
            self.gen += 1
        self._moved(before)
        self._solve_pending()  # also what an event that was then refused left pending
        self._snapshot_now = t
        return True

    def _moved(self, before: tuple[Schedule, int], solve: bool = True) -> None:
        """After time passed (the plan and event count were `before`): a new version if events
        were applied, else a re-timing if the plan moved (the stream and the robot loop wake
        for it; long polls wait for versions: re-timing to the clock is not news to them)."""
        s = self.session
        if len(s.events) != before[1]:
            self._changed(solve)
        elif s.schedule is not before[0]:
            self.stamp += 1
            self._refresh()
            self._wake(self._watchers)

    async def changed(self, version: int, timeout: float = 15.0) -> None:
        """Wait until the state is newer than `version` (or the timeout)."""
        if self.version <= version:
            await self._wait(self._waiters, timeout)

    async def moved(self, stamp: int, timeout: float = 15.0) -> None:
        """Wait until the page has something new to draw since `stamp` (or the timeout)."""
        if self.stamp <= stamp:
            await self._wait(self._watchers, timeout)

    @staticmethod
    async def _wait(waiters: list[asyncio.Future], timeout: float) -> None:
        """Wait to be woken (`_wake`) or for `timeout` seconds; a cancellation goes through."""
        loop = asyncio.get_running_loop()
        fut = loop.create_future()
        waiters.append(fut)
        timer = loop.call_later(timeout, _settle, fut)
        try:
            await fut
        finally:
            timer.cancel()
            with contextlib.suppress(ValueError):
                waiters.remove(fut)

    @staticmethod
    def _wake(waiters: list[asyncio.Future]) -> None:
        for fut in waiters[:]:
            _settle(fut)
        waiters.clear()

    def _changed(self, solve: bool = True) -> None:
        """After any change: solve what is pending (unless an event holding the lock is about
        to add to it), mark the snapshot stale, wake the listeners."""
        if solve:
            self._solve_pending()
        self.version += 1
        self.stamp += 1
        self._refresh()
        self._wake(self._waiters)
        self._wake(self._watchers)

    def _solve_pending(self) -> None:
        """Start this session's solve loop if a re-plan is pending and none runs."""
        self._note_asked()
        if self.session.pending and self.solvers is not None and self._solving is None:
            self._solving = asyncio.get_running_loop().create_task(self._solve_loop())

    def _note_asked(self) -> None:
        """When each pending re-plan was asked for (seen), for its timing."""
        del self._asked[len(self.session.pending) :]
        self._asked += [time.perf_counter()] * (len(self.session.pending) - len(self._asked))

    async def _solve_loop(self) -> None:
        """One solve in flight per session. A result overtaken by a newer request is dropped
        and solved again for the newest state, but only once in a row: the next one is
        installed even if overtaken, so a stream of re-timing reports cannot starve the plan.
        The request is built once a worker is free for it (`Solvers.turn`): it is the newest
        state, and fifty sessions asking at once do not build fifty requests on the loop."""
        s = self.session
        assert self.solvers is not None
        dropped = False
        try:
            while s.pending:
                self._note_asked()
                async with self.solvers.turn():
                    asked, gen, turn = len(s.pending), self.gen, time.perf_counter()
                    problem, hint = s.plan_request()
                    built = time.perf_counter()
                    try:
                        solved = await self.solvers.solve(s.config, problem, hint)
                    except Exception as exc:  # the server must outlive a broken solve
                        solved = _crashed(s.config.solver, exc)
                back = time.perf_counter()
                async with self.lock:
                    if len(s.pending) > asked and not dropped:
                        dropped = True
                        continue  # newest state wins: solve again for it
                    self._install(asked, solved.value)
                    self.solve_timing = {
                        "queued": turn - min(self._asked[:asked], default=turn),
                        "build": built - turn,
                        "worker": solved.wall,
                        "worker_cpu": solved.cpu,
                        "transfer": max(0.0, back - built - solved.wall),
                        "install": time.perf_counter() - back,
                        "superseded": dropped,
                    }
                    del self._asked[:asked]
                    dropped = False
                    self.planned_gen = gen
                    self._changed()
        finally:
            self._solving = None

    def _install(self, asked: int, schedule: Schedule) -> None:
        """(Holding the lock.) Install the plan solved for the first `asked` pending
        re-plans (what came after that solve started is solved next) and say what changed."""
        s = self.session
        trigger = "+".join(dict.fromkeys(s.pending[:asked]))
        del s.pending[:asked]
        started = {*s.done, *(e.task for e in (*s.running.values(), *s.called_off))}
        seen = s.schedule
        s.install(trigger, schedule)
        words = describe_changes(seen, s.schedule, self.human(), started)
        if words:  # a re-plan that changed nothing for the person is not news (the live region)
            self.changes.append({"t": s.now, "count": len(s.replans) - 1, "trigger": trigger, "lines": words})

    async def _planned(self, gen: int) -> None:
        """Wait until the plan covers event number `gen` (or nothing is left to solve)."""
        while (
            self.planned_gen < gen
            and self.session.pending
            and self._solving is not None  # a solve loop that died must not hang the request
            and not self.session.finished()
        ):
            await self.changed(self.version, timeout=5.0)

    # ------------------------------------------------------------ events
    def check(self, event: dict) -> None:
        """Raise Rejected (nothing changes) if the event does not fit the session now (what
        an instruction asks for is checked when it is worked out, `_work_out`)."""
        s, h = self.session, self.human()
        kind = event["type"]
        if s.finished():
            raise Rejected(409, "the session is finished")
        if kind == "task_started":
            self._check_start(event.get("task") or "", h)
        elif kind == "task_done":
            if h not in s.running:
                self._check_called_off(h)
                raise Rejected(409, "nothing to finish: you have not started a task")
            if event.get("task") and event["task"] != s.running[h].task:
                raise Rejected(409, f"you are doing {s.running[h].task}, not {event['task']}")
        elif kind == "pause":
            if s.paused_until.get(h):
                raise Rejected(409, "already paused")
        elif kind == "resume":
            if not s.paused_until.get(h):
                raise Rejected(409, "not paused")
        elif kind in ("task_declined", "task_undeclined", "question_answered"):
            self._check_decline(event, h)
        elif kind == "utterance":
            self._check_utterance((event.get("text") or "").strip())

    def _check_called_off(self, h: str) -> None:
        """A "done" for the task a goal change called off since the person's last one says so."""
        s = self.session
        off = [e for e in s.called_off if e.agent == h]
        last_done = max((e.end or 0.0 for e in s.done.values() if e.agent == h), default=-1.0)
        if off and (off[-1].end or 0.0) >= last_done:
            why = f"{off[-1].task} was called off at {clock_text(off[-1].end or 0.0)}"
            raise Rejected(409, f"{why}: {CALLED_OFF_WHY}")

    def _check_start(self, task: str, h: str) -> None:
        s = self.session
        if task not in s.graph.ids():
            raise Rejected(409, f"unknown task {task!r}; the plan has: {', '.join(s.graph.ids())}")
        if task in s.done or any(e.task == task for e in s.running.values()):
            raise Rejected(409, f"{task} is already done or under way")
        if h in s.running:
            raise Rejected(409, f"finish {s.running[h].task} first")
        if s.paused_until.get(h):
            raise Rejected(409, "you are paused; resume first")
        why = s.why_not_ready(task)
        if why is not None:
            raise Rejected(409, why)

    def _check_utterance(self, text: str) -> None:
        if not text:
            raise Rejected(422, "the instruction is empty")
        if len(text) > MAX_UTTERANCE:
            raise Rejected(413, f"the instruction is longer than {MAX_UTTERANCE} characters")

    def _check_decline(self, event: dict, human: str) -> None:
        s, task = self.session, event.get("task") or ""
        if event["type"] == "task_declined":
            try:
                s.check_decline(human, task)
            except SessionError as exc:
                raise Rejected(409, str(exc)) from None
        elif event["type"] == "task_undeclined" and task not in s.declined.get(human, set()):
            raise Rejected(409, f"you have not declined {task!r}; nothing to take back")
        elif event["type"] == "question_answered" and task not in s.questions:
            raise Rejected(409, f"no open question about {task!r}")

    async def apply(self, event: dict, wait: bool = False) -> bytes:
        """Validate, persist (before acknowledging), then feed the session; returns the new
        state (JSON). Its schedule is the plan re-timed to the event (`replanning` says a
        re-plan is being solved); `wait`: answer once that re-plan is installed instead."""
        async with self.lock:
            self._advance_locked()
            event = {**event, "t": self.clock()}
            h = self.human()
            if event["type"] in PERSONAL:
                event["agent"] = h
            if event["type"] == "task_done":
                ex = self.session.running.get(h)
                if event.get("task") is None and ex is not None:
                    event["task"] = ex.task
                event["paused"] = ex.paused if ex is not None else 0.0
            self.check(event)
            event = self._released_instead(event)
            typed = _parsed(event)
            if isinstance(typed, Utterance | Answered):
                await self._work_out(typed)
            await self._persist(typed)
            self._feed(typed)
            gen = self.gen
        if wait:
            await self._planned(gen)
        return self.state_json()

    async def _work_out(self, event: Utterance | Answered) -> None:
        """(Holding the lock, so the state stays as sent.) What an instruction or a 'drop'
        answer changes, worked out in a planner worker (in a thread without one) and
        `expect`ed by the session, so applying it is a look-up; Rejected 422 when it cannot
        be done, 503 when the worker died twice (nothing is stored or changed then)."""
        s = self.session
        if isinstance(event, Answered) and not event.drop:
            return  # the person keeps the task: nothing to work out
        key = decomposition_key(s, event.text) if isinstance(event, Utterance) else None
        kept = known(key)
        try:
            if self.planners is None:
                result, made = await asyncio.to_thread(work_out_change, s, event, kept)
            else:
                result, made = await self.planners.run(work_out_change, s.without_history(), event, kept)
        except BrokenProcessPool:
            what = "instruction" if isinstance(event, Utterance) else "answer"
            why = f"a planner worker process died twice working out this {what}; nothing was stored"
            raise Rejected(503, why + " or changed, send it again") from None
        remember(key, made)
        if isinstance(result, str):
            raise Rejected(422, for_console(result))
        s.expect(event, result)

    def _advance_locked(self) -> None:
        """`tick` for a holder of the lock: bring the plan to now before a new event (its
        re-plans are solved with the event's, or from the next tick if it is refused)."""
        t, s = self.clock(), self.session
        before = (s.schedule, len(s.events))
        for produced in [*self._end_processes(t), *s.advance(t)]:
            self._store(produced)
            self.gen += 1
        self._moved(before, solve=False)

    def _released_instead(self, event: dict) -> dict:
        """The person's "done" with a task that goes on by itself (a pot on the burner) means
        they have left it running: the process ends by itself (`_end_processes`)."""
        s = self.session
        task = event.get("task") or ""
        ids = {p.id for p in s.problem.tasks}
        if event["type"] != "task_done" or task not in ids or s.problem.task(task).unattended <= 0:
            return event
        return {"type": "task_released", "t": event["t"], "agent": event["agent"], "task": task}

    def _end_processes(self, t: float) -> list[Done]:
        """End the processes left running whose time is up by `t` (started, released, then
        their unattended seconds: the appliance's timer), in the order they end."""
        s = self.session
        ids = {p.id for p in s.problem.tasks}
        ends = []
        for task, ex in s.processes.items():
            unattended = s.problem.task(task).unattended if task in ids else 0.0
            end = (ex.released if ex.released is not None else ex.start) + unattended
            if end <= t:
                ends.append((end, task))
        out = []
        for end, task in sorted(ends):
            done = Done(t=max(end, s.now), agent=s.processes[task].agent, task=task)
            s.apply(done)
            out.append(done)
            self._task_over(done.agent, task)
        return out

    async def _persist(self, event: InputEvent) -> None:
        """Wait until the event is on disk (the loop serves others meanwhile)."""
        await asyncio.wrap_future(self._store(event))

    def _store(self, event: Event) -> Future[int]:
        """Queue an applied (or about to be applied) event for the disk, in order."""
        done = self.store.submit(self.id, event.to_dict())
        self.logged += 1
        return done

    def _feed(self, event: InputEvent) -> None:
        """Apply an input event already in the store (a heavy one's work is done: `_work_out`)."""
        s = self.session
        before = len(s.called_off)
        s.apply(event)
        self.gen += 1
        for ex in s.called_off[before:]:
            self._called_off(ex.agent, ex.task)
        self._changed()

    def _called_off(self, agent: str, task: str) -> None:
        """A goal change called off `agent`'s running task: stop the robot's executor, and
        say so (the person's own task: they can stop)."""
        run = self._executing.get(agent)
        if run is not None:
            run.cancel()
            self._task_over(agent, task)  # what the executor kept going for it stops too
        line = f"you can stop {task}" if agent == self.human() else f"the {agent} stopped {task}"
        count = len(self.session.replans) - 1
        lines = [f"{line}: {CALLED_OFF_WHY}"]
        self.changes.append({"t": self.session.now, "count": count, "trigger": "goal_change", "lines": lines})

    # ------------------------------------------------------------ the robot
    def start_robot(self) -> None:
        if self._robot_task is None:
            self._robot_task = asyncio.get_running_loop().create_task(self._robot_loop())

    async def _robot_loop(self) -> None:
        s = self.session
        robots = [a.id for a in s.team.agents if a.kind == "robot"]
        while not s.finished():
            for robot in robots:
                if robot in s.running:
                    continue
                queue = s.remaining_for(robot)
                if queue and s.why_not_ready(queue[0]) is None:
                    self._spawn(self._run_robot_task(robot, queue[0]))
            await self.moved(self.stamp, timeout=1.0)  # a re-timing may reorder its queue

    async def _run_robot_task(self, robot: str, task: str) -> None:
        s = self.session
        async with self.lock:
            if robot in s.running or task not in s.remaining_for(robot) or s.why_not_ready(task) is not None:
                return
            self._advance_locked()
            event = parse_input({"type": "task_started", "task": task, "agent": robot, "t": self.clock()})
            await self._persist(event)
            self._feed(event)
        await self._finish_robot_task(robot)

    async def _finish_robot_task(self, robot: str) -> None:
        """Hand the task to the executor with what is left of its planned seconds (the start
        was logged a moment ago, or before a restart), then log it as done or failed (or,
        for a process that goes on by itself, as left running, as the person's "done" is).

        Counting from the logged start keeps a simulated robot on its plan however long the
        start took to reach the disk: under load that lag alone made every robot task
        "late" by more than epsilon, and each one asked for a re-plan."""
        s = self.session
        ex = s.running[robot]
        # a process that goes on by itself (the coffee brewing) frees the robot once started
        ptask = s.problem.find_task(ex.task)
        unattended = ptask.unattended if ptask is not None else 0.0
        seconds = ex.start + ex.planned - unattended - self.clock()
        run = asyncio.ensure_future(self._execute(robot, ex.task, seconds))
        self._executing[robot] = run
        try:
            result = await run
        except asyncio.CancelledError:
            if s.running.get(robot) is ex:
                raise  # the server stops, not a call-off
            return
        finally:
            self._executing.pop(robot, None)
        async with self.lock:
            if s.running.get(robot) is not ex:
                return  # called off by a goal change while the robot finished
            self._advance_locked()
            t = self.clock()
            data: dict = {"type": "task_done", "task": ex.task, "agent": robot, "t": t, "paused": 0.0}
            if unattended > 0:  # left running: it ends by itself (`_end_processes`)
                data = {"type": "task_released", "task": ex.task, "agent": robot, "t": t}
            if not result.ok:
                data = {"type": "execution_failed", "task": ex.task, "agent": robot, "t": t}
                data["reason"] = result.reason
            event = parse_input(data)
            await self._persist(event)
            self._feed(event)
        if result.ok and unattended <= 0:
            self._task_over(robot, ex.task)

    def _task_over(self, agent: str, task: str) -> None:
        """A task the executor carried out is over (its process too): let it stop what it
        kept going for it (`RobotExecutor.task_ended`: AI2-THOR's stove is switched off)."""
        ended = getattr(self.executor, "task_ended", None)
        if ended is not None and self.session.kind(agent) == "robot":
            graph = self.session.graph  # a task called off may be in the new goal's graph no more
            self._spawn(ended(agent, graph.get(task) if task in graph.ids() else SubTask.parse(task)))

    async def _execute(self, robot: str, task: str, seconds: float) -> ExecutionResult:
        """Hand the task to the executor; an exception it raises is a failure with its message."""
        s = self.session
        assert self.executor is not None
        locations = ground_graph(s.graph, s.scene, s.estimate.work_area)[task]
        try:
            result = await self.executor.execute(robot, s.graph.get(task), locations, max(0.0, seconds))
        except Exception as exc:  # a robot bridge's bug fails that task
            return ExecutionResult.failed(0.0, f"{type(self.executor).__name__}: {exc}")
        if not isinstance(result, ExecutionResult):
            name = type(self.executor).__name__
            return ExecutionResult.failed(0.0, f"{name}.execute returned {result!r}, not an ExecutionResult")
        return result

    def _spawn(self, coro) -> None:
        """Run in the background, keeping a reference so the task is not collected."""
        task = asyncio.get_running_loop().create_task(coro)
        self._background.add(task)
        task.add_done_callback(self._background.discard)

    def resume_robot(self) -> None:
        """After a restart: plan the replayed state, finish what the robot was doing when
        the server stopped."""
        if self.session.pending:
            self._changed()
        for agent in list(self.session.running):
            if self.session.kind(agent) == "robot":
                self._spawn(self._finish_robot_task(agent))
        self.start_robot()
