"""The closed loop: a Session is a state machine fed by events.

Events: task started, task done, progress report, pause, resume, new utterance.
The Session keeps the world state, what is done and running, a duration learner, and
the current schedule; it re-plans on the verifier's triggers:

- xi1 (performance): when a robot finishes a task, the human reports progress on the
  parallel task; if the implied duration differs from the plan by more than epsilon,
  the schedule is re-solved with the learned durations (any agent, person or robot,
  finishing off its plan by more than epsilon re-plans too: what the new durations say
  may hand the next task to someone else), and so does a process ending on its own (a pot
  boiled) when what was learned meanwhile moves a task still to start by more than
  epsilon. Every observed duration, of any agent, updates the `DurationLearner`
  (heron.learning: physics x verb factor x agent factor);
- xi2 (pause): the human is unavailable until resume; re-solve;
- xi3 (goal change): the new utterance is decomposed against the current state; what
  is done stays done, what the new goal contradicts is undone; re-estimate, re-solve;
- decline: a person will not do a task; it leaves them for the rest of the session (until
  they take it back) and is re-planned to another capable agent. If nobody else can do
  it, the task and what waits on it are held and the session asks whether to drop that
  part of the goal (`questions`); it never fails silently (see heron.decline).

Done and running tasks never move. Every handled event and every re-plan is logged
(JSON lines), so `replay` feeds the same events to a fresh Session and gets the same
run. The same code serves simulated trials (heron.simulate), replays and live use.
"""

from __future__ import annotations

import copy
import math
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import lru_cache
from graphlib import TopologicalSorter
from typing import Any, Literal

from pydantic import Field

from heron.agents import Team
from heron.decline import Question, blocked_by, goal_without, only_serving, question_text
from heron.decompose import DECOMPOSERS, Decomposer
from heron.errors import ScheduleError, SessionError
from heron.estimate import ESTIMATORS, Estimate, Estimator, nobody_can
from heron.events import (
    Answered,
    Asked,
    CalledOff,
    Declined,
    Departed,
    Done,
    Event,
    EventError,
    ExecutionFailed,
    Failed,
    Incapable,
    Pause,
    Progress,
    Released,
    Replanned,
    Resume,
    SessionStarted,
    Started,
    StepReplan,
    Stopped,
    Undeclined,
    Utterance,
)
from heron.learning import DurationLearner, HierarchicalLearner
from heron.model import Frozen
from heron.problem import AgentTravel, Entry, PlannedTask, Problem, RunningTask, Schedule, Stability
from heron.scene import Scene
from heron.schedule import SCHEDULERS, solve
from heron.schedule.stability import Churn, plan_churn
from heron.tasks import Condition, SubTask, TaskGraph
from heron.world import StepFailed, World, primitive_count

#: Why a goal change calls a running task off (the log's record, the trace, the console).
CALLED_OFF_WHY = "the new goal does not need it"

Trigger = Literal["initial", "performance", "pause", "resume", "goal_change", "step", "decline"]


class SessionConfig(Frozen):
    """How a Session plans and reacts (HERON's defaults; baselines change them)."""

    #: A name in the scheduler registry (`heron.schedule.SCHEDULERS`) and options for it;
    #: the Session always asks for the solver's reproducible settings, so replay is exact.
    solver: str = "cpsat"
    solver_options: dict[str, Any] = {}
    time_limit: float = 10.0
    epsilon: float = 1.0
    execution: Literal["event", "time"] = "event"
    replan_on: tuple[str, ...] = ("performance", "pause", "goal_change", "decline")
    goal_changes: Literal["replan", "ignore"] = "replan"
    #: A goal change calls off a running task the new goal does not need (the robot
    #: reaching for the apple when the person says "no apple"): its agent is free at once.
    call_off_unneeded: bool = True
    #: Plan with what the learner learns during the run (False: keep the durations known
    #: at the start; observations still reach the learner, e.g. for the calibration store).
    learn_online: bool = True
    #: Keep the current plan consistent with the clock between re-plans (see `Session.advance`).
    #: Static baselines keep their plan's clock times, as their papers execute them.
    retime: bool = True
    #: Re-plans keep each person's tasks, order and next start where they were, within
    #: `stability_tolerance` of the remaining time or `stability_seconds` of the best
    #: makespan, whichever is smaller (heron.schedule.stability; CP-SAT only).
    stability: bool = False
    stability_tolerance: float = Field(0.02, ge=0)
    stability_seconds: float = Field(3.0, ge=0)


@dataclass
class Executed:
    task: str
    agent: str
    start: float
    end: float | None = None
    travel: float = 0.0
    planned: float = 0.0  # the planner's duration when it started, pauses included
    paused: float = 0.0
    estimate: float = 0.0  # the planner's duration when it started, without pauses
    actual: float = 0.0  # how long it took, without pauses
    released: float | None = None  # when its agent left it running on its own (unattended)


@dataclass
class Replan:
    time: float
    trigger: str
    count: int
    schedule: Schedule
    churn: list[Churn] = field(default_factory=list)  # what it changed for each person


@dataclass(frozen=True)
class GoalChange:
    """What an instruction, or an answer that drops part of the goal, does to the task
    graph, worked out from the state before it without changing it (`Session.work_out`),
    so a worker process can work it out on a copy and the session apply it as a look-up."""

    #: The new task graph; None: the instruction asks for the goal it already has.
    graph: TaskGraph | None = None
    #: Its estimate; None: the graph only scores the run (goal changes are ignored).
    estimate: Estimate | None = None
    #: Goal conditions given up (a 'drop' answer).
    lost: tuple[str, ...] = ()
    #: Running tasks the new goal does not need: called off when it is applied.
    called_off: tuple[str, ...] = ()


@dataclass
class Session:
    """One collaboration run. Drivers `apply` events (or call the event methods) in time order.

    The estimator and decomposer are injected (any implementation of their Protocol;
    by default the registries' `physics` and `recipes`); the scheduler is named by
    `config.solver` and always reached through the validating `heron.schedule.solve`.
    """

    scene: Scene
    team: Team
    graph: TaskGraph
    config: SessionConfig = field(default_factory=SessionConfig)
    estimator: Estimator = field(default_factory=lambda: ESTIMATORS.create("physics"))
    decomposer: Decomposer = field(default_factory=lambda: DECOMPOSERS.create("recipes"))
    learner: DurationLearner | None = None
    world: World = field(init=False)
    initial_graph: TaskGraph = field(init=False)
    estimate: Estimate = field(init=False)
    schedule: Schedule = field(init=False)
    done: dict[str, Executed] = field(default_factory=dict)
    running: dict[str, Executed] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    abandoned: set[str] = field(default_factory=set)
    violations: list[str] = field(default_factory=list)
    replans: list[Replan] = field(default_factory=list)
    events: list[Event] = field(default_factory=list)
    initial: dict[tuple[str, str], float] = field(default_factory=dict)
    scored_graph: TaskGraph | None = None
    paused_until: dict[str, float] = field(default_factory=dict)
    location: dict[str, str | None] = field(default_factory=dict)
    #: Agents on their way to a task (`depart`): where they will be and when, until they start.
    heading: dict[str, tuple[str | None, float]] = field(default_factory=dict)
    #: (task, agent) pairs an executor failed on: the re-plan gives the task to someone else.
    excluded: set[tuple[str, str]] = field(default_factory=set)
    execution_failures: list[str] = field(default_factory=list)
    stopped: str | None = None
    declined: dict[str, set[str]] = field(default_factory=dict)
    questions: dict[str, Question] = field(default_factory=dict)
    dropped: list[str] = field(default_factory=list)
    #: Unattended tasks left running on their own (a pot boiling), by task: they hold no agent.
    processes: dict[str, Executed] = field(default_factory=dict)
    #: Running tasks a goal change called off (`end`: when), in order: drivers stop them.
    called_off: list[Executed] = field(default_factory=list)
    now: float = 0.0
    #: Set by a driver that solves elsewhere (the console's worker processes): a re-plan is
    #: then queued in `pending` and installed by `install()`; the re-timed plan serves meanwhile.
    deferred: bool = False
    pending: list[str] = field(default_factory=list)
    #: A change worked out elsewhere for the next event (`expect`): (events logged, event, change).
    expected: tuple[int, Event, GoalChange] | None = field(
        default=None, init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        self.world = World.initial(self.scene)
        self.initial_graph = self.graph
        if self.learner is None:
            self.learner = HierarchicalLearner.for_team(self.team)
        self._frozen: dict[tuple[str, str, float | None], float] = {}
        self.location = {a.id: None for a in self.team.agents}
        self.estimate = self.estimator.estimate(self.graph, self.scene, self.team)
        self.initial = {
            (t.id, a): d * self.factor(a, t.id) for t in self.problem.tasks for a, d in t.duration.items()
        }
        goal = self.graph.goal.utterance if self.graph.goal else ""
        self._log(SessionStarted(goal=goal, tasks=tuple(self.graph.ids())))
        self._replan("initial")

    # ------------------------------------------------------------------ queries
    @property
    def problem(self) -> Problem:
        return self.estimate.problem

    def kind(self, agent: str) -> str:
        return self.team.get(agent).kind

    def remaining_for(self, agent: str) -> list[str]:
        """The agent's scheduled tasks not yet started, in schedule order."""
        taken = set(self.done) | self.abandoned | {e.task for e in self.running.values()}
        taken |= self.declined.get(agent, set()) | set(self.processes)
        # A plan solved for an earlier goal may name tasks the graph no longer has.
        current = set(self.graph.ids())
        seq = [
            e for e in self.schedule.entries if e.agent == agent and e.task not in taken and e.task in current
        ]
        return [e.task for e in sorted(seq, key=lambda e: (e.start, e.task))]

    def planned_start(self, task: str) -> float | None:
        return next((e.start for e in self.schedule.entries if e.task == task), None)

    def waiting_for(self, task: str) -> list[str]:
        """The predecessors of `task` not done yet."""
        return [a for a, b in self.graph.deps if b == task and a not in self.done]

    def preds_done(self, task: str) -> bool:
        return not self.waiting_for(task)

    def why_not_ready(self, task: str) -> str | None:
        """Why `task` cannot begin now (a predecessor, or the world: an object in use), or None.

        A live driver starts a task only when this is None, so a start is never refused
        by the world (which would abandon the task).
        """
        if waiting := self.waiting_for(task):
            return f"{task} waits for {', '.join(waiting)}"
        try:
            self.world.check(self.graph.get(task))
        except StepFailed as exc:
            return str(exc)
        return None

    def stalled(self) -> list[str]:
        """What each agent waits for when nobody can move although tasks are left; [] otherwise.

        Nobody runs a task, no process runs on its own (a pot boiling), no re-plan is
        pending, nobody is paused, no question is open, and no agent's next planned task
        can begin.
        """
        if self.finished() or self.running or self.processes or self.pending or self.questions:
            return []
        if any(until > self.now for until in self.paused_until.values()):
            return []
        reasons = []
        for agent in (a.id for a in self.team.agents):
            queue = self.remaining_for(agent)
            if queue:
                why = self.why_not_ready(queue[0])
                if why is None:
                    return []
                reasons.append(f"{agent}: {why}")
        left = [t for t in self.graph.ids() if t not in self.done and t not in self.abandoned]
        planned = {e.task for e in self.schedule.entries}
        unplanned = [t for t in left if t not in planned]
        if unplanned:
            reasons.append(f"not planned for anyone: {', '.join(unplanned)}")
        lost = [t for t in self.graph.ids() if t in self.abandoned]
        if lost:
            reasons.append(f"abandoned: {', '.join(lost)}")
        return reasons

    def factor(self, agent: str, task: str) -> float:
        """The learned factor on the estimator's seconds of `task` for `agent`."""
        verb = verb_of(task)
        learner: DurationLearner = self.learner  # type: ignore[assignment]
        ptask = self.problem.find_task(task)
        estimate = ptask.attended(agent) if ptask is not None and agent in ptask.duration else None
        if self.config.learn_online:
            return learner.factor(agent, verb, estimate)
        if (agent, verb, estimate) not in self._frozen:
            self._frozen[agent, verb, estimate] = learner.factor(agent, verb, estimate)
        return self._frozen[agent, verb, estimate]

    def planned_duration(self, task: str, agent: str) -> float:
        """The planner's duration for `task` on `agent`: the estimate with its attended part
        x the learned factor (an unattended process takes what it takes)."""
        ptask = self.problem.task(task)
        base = ptask.duration.get(agent)
        if base is None:  # a task the planner thinks the agent cannot do
            base = max(ptask.duration.values(), default=0.0)
        return ptask.scaled(agent, self.factor(agent, task), base)

    def observe(self, task: str, agent: str, actual: float, attended: bool = False) -> None:
        """Tell the learner how long `task` took (or will take) on `agent`, pauses excluded.

        The learner sees the attended part only: `actual` is that part already when
        `attended`, else the task's unattended seconds are taken off it."""
        ptask = self.problem.find_task(task)
        if self.learner is None or ptask is None or agent not in ptask.duration:
            return
        base = ptask.attended(agent)
        if not attended:
            actual = max(0.0, actual - min(ptask.unattended, actual))
        if base > 0:
            self.learner.observe(task, agent, verb_of(task), base, actual)

    def finished(self) -> bool:
        """Every task of the current goal is done and no question is open (or the session stopped)."""
        if self.stopped is not None:
            return not self.running
        return (
            all(t in self.done for t in self.graph.ids())
            and not self.running
            and not self.processes
            and not self.questions
        )

    def capable_others(self, task: str) -> list[str]:
        """Agents the planner thinks can do `task`, minus everyone who declined it."""
        ptask = self.problem.find_task(task)
        base = ptask.duration if ptask is not None else {}
        return [a for a in base if task not in self.declined.get(a, set()) and (task, a) not in self.excluded]

    def busy_time(self, kind: str) -> float:
        return sum((e.end or 0.0) - e.start for e in self.done.values() if self.kind(e.agent) == kind)

    # ------------------------------------------------------------------ events
    def apply(self, event: Event) -> Any:
        """Apply one input event (in time order); logs it and re-plans on the verifier's triggers.

        Returns what the matching method returns (`start`: whether the step could begin,
        `finish`: the executed task, `report_progress`: whether it re-planned).
        """
        handler = self._handlers().get(type(event))
        if handler is None:
            raise EventError(f"a Session cannot apply a {event.type!r} event (it is a record, not an input)")
        self.now = max(self.now, event.t)
        # The plan as of the event's time first: a live session re-times between events
        # too (`advance`, at whatever moments it is read), and re-timing never moves a task
        # earlier, so without this step a replay of the same events would hold other times.
        self._retime()
        try:
            result = handler(event)
        finally:
            self.expected = None  # an expectation is for the next event only
        self._retime()
        return result

    def advance(self, t: float) -> list[Event]:
        """Time passes without an event: keep the plan consistent with the clock.

        A running task past its planned end is reported as the verifier's xi1 report
        would: it takes at least as long as it has taken so far (a `Progress` event with
        that lower bound, which updates the learned durations and re-plans). The first
        report comes once the overrun exceeds epsilon, the simulator's threshold; each
        later one once the task has overrun its last report by more than epsilon and
        by more than it had overrun at that report (`_overrun_due`), so a task that stays
        late re-plans at overruns of about 1, 2, 4, 8 ... epsilon, not on every tick.
        Between reports the task is extended to now and everything after it shifts
        (`_retime`). Returns the input events this produced (a driver persists them;
        replay applies them).
        """
        self.now = max(self.now, t)
        produced: list[Event] = []
        if self.now < self.quiet_until():  # nothing is due to move yet (a live server asks often)
            return produced
        if self.config.retime and "performance" in self.config.replan_on and not self.finished():
            for agent, ex in sorted(self.running.items()):
                if self.config.learn_online and self._overrun_due(ex):
                    event = Progress(t=self.now, agent=agent, implied_total=round(self.now - ex.start, 3))
                    self.apply(event)
                    produced.append(event)
        self._retime()
        return produced

    def quiet_until(self) -> float:
        """Until when time passing alone changes nothing (`advance` would move no task and
        report no overrun): the earliest planned start of a task not begun, planned end of
        a running task or process, and end of a pause."""
        runs = (*self.running.values(), *self.processes.values())
        started = set(self.done) | {ex.task for ex in runs}
        times = [e.start for e in self.schedule.entries if e.task not in started]
        times += [ex.start + ex.planned for ex in runs]
        times += [until for until in self.paused_until.values() if until > self.now]
        return min(times, default=math.inf)

    def _overrun_due(self, ex: Executed) -> bool:
        """Whether `ex` has overrun its current plan by more than epsilon and by more than
        the overrun already reported (its plan minus its estimate at the start, pauses out)."""
        late = self.now - (ex.start + ex.planned)
        reported = max(0.0, ex.planned - ex.paused - ex.estimate)
        return late > max(self.config.epsilon, reported)

    def _handlers(self) -> dict[type, Callable[[Any], Any]]:
        return {
            Started: self._on_started,
            Incapable: self._on_incapable,
            ExecutionFailed: self._on_execution_failed,
            Done: self._on_done,
            Progress: self._on_progress,
            Pause: self._on_pause,
            Resume: self._on_resume,
            Utterance: self._on_utterance,
            StepReplan: self._on_step_replan,
            Declined: self._on_declined,
            Undeclined: self._on_undeclined,
            Answered: self._on_answered,
            Released: self._on_released,
            Departed: self._on_departed,
        }

    def start(self, task: str, agent: str, t: float, travel: float = 0.0) -> bool:
        """Agent begins `task` at `t`; False (and a recorded failure) if it cannot."""
        return bool(self.apply(Started(t=t, task=task, agent=agent, travel=travel)))

    def fail(self, task: str, agent: str, t: float, reason: str) -> None:
        """A task could not be done at all (e.g. the agent is truly incapable)."""
        self.apply(Incapable(t=t, task=task, agent=agent, reason=reason))

    def execution_failed(self, task: str, agent: str, t: float, reason: str) -> None:
        """A robot executor reported failure: re-plan the task onto another agent, else stop."""
        self.apply(ExecutionFailed(t=t, task=task, agent=agent, reason=reason))

    def finish(self, agent: str, t: float, paused: float = 0.0) -> Executed:
        """Agent finishes its running task at `t` (`paused`: seconds of pause inside it)."""
        done: Executed = self.apply(Done(t=t, agent=agent, paused=paused))
        return done

    def report_progress(self, human: str, t: float, implied_total: float) -> bool:
        """xi1: the human says how long their current (or last) task takes in all."""
        return bool(self.apply(Progress(t=t, agent=human, implied_total=implied_total)))

    def pause(self, human: str, t: float, duration: float) -> None:
        """xi2: the human stops for `duration` seconds."""
        self.apply(Pause(t=t, agent=human, duration=duration))

    def resume(self, human: str, t: float) -> None:
        """The human is back; an early return gives the unused pause back and may re-plan."""
        self.apply(Resume(t=t, agent=human))

    def utterance(self, text: str, t: float) -> None:
        """xi3: a new instruction; re-decompose against the current state and re-plan."""
        self.apply(Utterance(t=t, text=text))

    def decline(self, agent: str, task: str, t: float) -> None:
        """The person will not do `task`: it leaves them; re-plan it, or ask if nobody else can."""
        self.apply(Declined(t=t, agent=agent, task=task))

    def undecline(self, agent: str, task: str, t: float) -> None:
        """The person will do `task` after all (answers 'keep' to a question, or says so)."""
        self.apply(Undeclined(t=t, agent=agent, task=task))

    def answer(self, task: str, drop: bool, t: float) -> None:
        """Answer the open question about `task`: drop that part of the goal, or keep the task."""
        self.apply(Answered(t=t, task=task, drop=drop))

    def release(self, agent: str, t: float) -> None:
        """`agent` has done the attended part of its unattended task and leaves it running."""
        ex = self.running.get(agent)
        self.apply(Released(t=t, agent=agent, task=ex.task if ex else ""))

    def finish_process(self, task: str, t: float) -> None:
        """An unattended process left running (see `release`) has ended by itself."""
        if task not in self.processes:
            raise SessionError(
                f"{task} is not a process left running; running: {', '.join(self.processes) or 'none'}"
            )
        self.apply(Done(t=t, agent=self.processes[task].agent, task=task))

    def _on_released(self, ev: Released) -> None:
        ex = self.running.get(ev.agent)
        if ex is None or ex.task != ev.task:
            raise EventError(
                f"'task_released' for {ev.task!r} at {self.now:.2f}s, but {ev.agent!r} is not doing it"
            )
        self.processes[ev.task] = self.running.pop(ev.agent)
        ex.released = self.now
        self.location[ev.agent] = self._end_location(ev.task)
        self._log(ev)
        ptask = self.problem.find_task(ev.task)
        known = ptask is not None and ptask.unattended > 0 and ptask.attended(ev.agent) > 0
        if known:  # learn from the attended part
            self.observe(ev.task, ev.agent, self.now - ex.start - ex.paused, attended=True)

    def depart(self, agent: str, task: str, t: float, travel: float) -> None:
        """`agent` sets off toward `task`'s start, there after `travel` seconds (no re-plan)."""
        self.apply(Departed(t=t, agent=agent, task=task, travel=travel))

    def _on_departed(self, ev: Departed) -> None:
        self._log(ev)
        if (ptask := self.problem.find_task(ev.task)) is not None:
            self.heading[ev.agent] = (ptask.start_location, self.now + ev.travel)

    def step_replan(self, t: float) -> None:
        """Re-plan now (for step-wise policies that re-decide after every step)."""
        self.apply(StepReplan(t=t))

    def _on_started(self, ev: Started) -> bool:
        task, agent, t = ev.task, ev.agent, self.now
        self._log(ev)
        self.heading.pop(agent, None)
        missing = self.waiting_for(task)
        if missing:
            self.violations.append(f"{task} started at {t:.2f}s before {', '.join(missing)} finished")
        try:
            self.world.start(self.graph.get(task), agent)
        except StepFailed as exc:
            self.failures.append(str(exc))
            self.abandoned.add(task)
            self._log(Failed(task=task, agent=agent, reason=str(exc)))
            return False
        planned = self.planned_duration(task, agent)
        self.running[agent] = Executed(task, agent, t, travel=ev.travel, planned=planned, estimate=planned)
        if self._take_back(agent, task):
            if "decline" in self.config.replan_on:
                self._replan("decline")  # what the decline held returns to the plan
            return True
        meant = next((e.agent for e in self.schedule.entries if e.task == task), agent)
        if meant != agent and "performance" in self.config.replan_on:
            self._replan("performance")  # someone took another agent's task: that agent's plan changes
        return True

    def _take_back(self, agent: str, task: str) -> bool:
        """Doing a task counts as taking back its decline, as answering 'keep' would: the
        decline is withdrawn and the question about it goes. True if there was either."""
        declined = task in self.declined.get(agent, set())
        if declined:
            self.declined[agent].discard(task)
        return self.questions.pop(task, None) is not None or declined

    def _on_incapable(self, ev: Incapable) -> None:
        self.running.pop(ev.agent, None)
        if ev.task in self.graph.ids():
            self.world.busy.pop(self.graph.get(ev.task).obj, None)
        self.failures.append(ev.reason)
        self.abandoned.add(ev.task)
        self._log(ev)

    def _on_execution_failed(self, ev: ExecutionFailed) -> None:
        """A robot executor reported failure: re-plan the task onto another agent, else stop."""
        task, agent, reason = ev.task, ev.agent, ev.reason
        self.running.pop(agent, None)
        if task in self.graph.ids():
            self.world.busy.pop(self.graph.get(task).obj, None)
        self.excluded.add((task, agent))
        self.execution_failures.append(f"{task} on {agent} at {self.now:.2f}s: {reason}")
        self._log(ev)
        ptask = self.problem.find_task(task)
        if ptask is None:
            self._stop(task, f"{task} failed on {agent} ({reason}) and is no longer planned")
            return
        others = [a for a in ptask.duration if (task, a) not in self.excluded]
        if not others:
            self._stop(task, f"{task} failed on {agent} ({reason}) and no other agent can do it; stopping")
            return
        self._replan("execution_failure")

    def _stop(self, task: str, reason: str) -> None:
        self.failures.append(reason)
        self.abandoned.add(task)
        self.stopped = reason
        self._log(Stopped(reason=reason))

    def _on_done(self, ev: Done) -> Executed:
        agent, t = ev.agent, self.now
        if ev.task is not None and ev.task in self.processes:  # an unattended process ends by itself
            ex = self.processes.pop(ev.task)
            ex.end = t
            self.world.finish(
                self.graph.get(ex.task) if ex.task in self.graph.ids() else SubTask.parse(ex.task)
            )
            self.done[ex.task] = ex
            self._log(Done(agent=ex.agent, task=ex.task, paused=ev.paused))
            if "performance" in self.config.replan_on and not self.finished() and self._plan_stale():
                self._replan("performance")
            return ex
        if agent not in self.running:
            raise EventError(f"'task_done' for {agent!r} at {t:.2f}s, but {agent!r} is running no task")
        ex = self.running.pop(agent)
        ex.end = t
        ex.actual = t - ex.start - ev.paused
        task = SubTask.parse(ex.task) if ex.task not in self.graph.ids() else self.graph.get(ex.task)
        self.world.finish(task)
        self.done[ex.task] = ex
        self.location[agent] = self._end_location(ex.task)
        self._log(Done(agent=agent, task=ex.task, paused=ev.paused))
        self.observe(ex.task, agent, ex.actual)
        late = abs(ex.actual - (ex.planned - ex.paused)) > self.config.epsilon
        if late and "performance" in self.config.replan_on and not self.finished():
            self._replan("performance")
        return ex

    def _plan_stale(self) -> bool:
        """Whether what was learned since the plan moves a task still to start by more than
        epsilon (its planned duration now against the plan's)."""
        started = self._started()
        return any(
            abs(self.planned_duration(e.task, e.agent) - (e.end - e.start)) > self.config.epsilon
            for e in self.schedule.entries
            if e.task not in started and self.problem.find_task(e.task) is not None
        )

    def _on_progress(self, ev: Progress) -> bool:
        human, implied_total = ev.agent, ev.implied_total
        self._log(ev)
        ex = self.running.get(human)
        planned = ex.planned if ex else None
        if planned is None:
            last = [e for e in self.done.values() if e.agent == human]
            if not last:
                return False
            planned = max(last, key=lambda e: e.end or 0.0).planned
        if ex is not None:
            self.observe(ex.task, human, implied_total - ex.paused)
        if abs(implied_total - planned) <= self.config.epsilon or "performance" not in self.config.replan_on:
            return False
        if ex is not None:
            ex.planned = implied_total
        self._replan("performance")
        return True

    def _on_pause(self, ev: Pause) -> None:
        self.paused_until[ev.agent] = self.now + ev.duration
        self._log(ev)
        ex = self.running.get(ev.agent)
        if ex is not None:
            ex.planned += ev.duration
            ex.paused += ev.duration
        if "pause" in self.config.replan_on:
            self._replan("pause")

    def _on_resume(self, ev: Resume) -> None:
        t = self.now
        until = self.paused_until.pop(ev.agent, None)
        self._log(ev)
        ex = self.running.get(ev.agent)
        if until is not None and until > t and ex is not None:
            ex.planned -= until - t
            ex.paused -= until - t
        if "resume" in self.config.replan_on and until is not None and until > t:
            self._replan("resume")

    def _on_utterance(self, ev: Utterance) -> None:
        self._log(ev)
        change = self._change_for(ev)
        if change.graph is None:
            return  # said again (a second person repeats it): nothing to re-plan
        if change.estimate is None:
            self.scored_graph = change.graph  # the person still wants it: success is judged on it
            return
        for task in change.called_off:
            self._call_off(task)
        self.graph, self.estimate = change.graph, change.estimate
        self._replan("goal_change")

    def _call_off(self, task: str) -> None:
        """Stop the running `task` (the new goal does not need it): its agent is free now,
        where the task began, and the world is as if it had not started."""
        ex = next(e for e in self.running.values() if e.task == task)
        del self.running[ex.agent]
        self.world.busy.pop(self.graph.get(task).obj, None)
        start = self.problem.task(task).start_location
        if start is not None:
            self.location[ex.agent] = start
        ex.end = self.now
        self.called_off.append(ex)
        self._log(CalledOff(task=task, agent=ex.agent, reason=CALLED_OFF_WHY))

    def work_out(self, event: Utterance | Answered) -> GoalChange:
        """What `event` (an instruction, or an answer that drops part of the goal) changes,
        worked out from the state now, which it leaves as it is. Raises HeronError when
        the instruction cannot be decomposed or planned from here (nothing changes)."""
        if isinstance(event, Answered):
            if event.task not in self.questions:
                raise SessionError(f"no open question about {event.task!r}")
            tasks = list(self.questions[event.task].tasks)
            graph, lost = goal_without(self.graph, self.world, tasks, set(self.done))
            # The rest of the goal planned again, as an instruction's: the steps that only
            # served the dropped part (fetching the tomato no one will slice) go too, and a
            # running one is called off as for any goal change.
            merged, off = self._merge(graph, call_off=self.config.call_off_unneeded)
            estimate = self.estimator.estimate(merged, self.scene, self.team)
            return GoalChange(merged, estimate, tuple(lost), called_off=off)
        new = self.decomposer.decompose(event.text, self.scene, current=self.graph.goal)
        if self._same_goal(new):
            return GoalChange()
        if self.config.goal_changes == "ignore" or "goal_change" not in self.config.replan_on:
            return GoalChange(self._merge(new, call_off=False)[0])
        merged, off = self._merge(new, call_off=self.config.call_off_unneeded)
        return GoalChange(merged, self.estimator.estimate(merged, self.scene, self.team), called_off=off)

    def expect(self, event: Utterance | Answered, change: GoalChange) -> None:
        """Apply `change`, worked out for `event` from this very state (by `work_out`, e.g.
        in a worker process), if `event` is the next one applied: a look-up, not the work."""
        self.expected = (len(self.events), event.model_copy(update={"t": 0.0}), change)

    def without_history(self) -> Session:
        """A shallow copy without the logs that grow with the run (events, re-plans): all
        `work_out` reads, cheap to send to a worker process."""
        view = copy.copy(self)
        view.events, view.replans, view.expected = [], [], None
        return view

    def _change_for(self, event: Utterance | Answered) -> GoalChange:
        """(Right after logging `event`.) The change `expect`ed for it at this state, else
        worked out now."""
        expected = self.expected
        untimed = event.model_copy(update={"t": 0.0})
        if expected is not None and expected[0] == len(self.events) - 1 and expected[1] == untimed:
            return expected[2]
        return self.work_out(event)

    def _same_goal(self, new: TaskGraph) -> bool:
        """Whether `new` asks for exactly the conditions the goal already has."""
        current = (self.scored_graph or self.graph).goal
        if new.goal is None or current is None:
            return False
        return set(new.goal.conditions) == set(current.conditions)

    def check_decline(self, agent: str, task: str) -> None:
        """Raise SessionError naming the problem if `agent` cannot decline `task` now."""
        if agent not in {a.id for a in self.team.agents} or self.kind(agent) != "human":
            humans = ", ".join(a.id for a in self.team.agents if a.kind == "human")
            raise SessionError(f"only a person can decline a task; {agent!r} is not one (people: {humans})")
        if task not in self.graph.ids():
            raise SessionError(
                f"cannot decline {task!r}: it is not in the plan ({', '.join(self.graph.ids())})"
            )
        if task in self.done or any(e.task == task for e in self.running.values()):
            raise SessionError(f"cannot decline {task}: it is already done or under way")
        if task in self.declined.get(agent, set()):
            raise SessionError(f"{agent} has already declined {task}")

    def _on_declined(self, ev: Declined) -> None:
        """The person will not do `task`: it leaves them; re-plan it, or ask if nobody else can."""
        agent, task = ev.agent, ev.task
        self.check_decline(agent, task)
        self.declined.setdefault(agent, set()).add(task)
        self._log(ev)
        if not self.capable_others(task):
            self._ask(agent, task)
        if "decline" in self.config.replan_on:
            self._replan("decline")

    def _on_undeclined(self, ev: Undeclined) -> None:
        """The person will do `task` after all (answers 'keep' to a question, or says so)."""
        agent, task = ev.agent, ev.task
        if task not in self.declined.get(agent, set()):
            raise SessionError(f"{agent} has not declined {task!r}; nothing to take back")
        self.declined[agent].discard(task)
        self.questions.pop(task, None)
        self._log(ev)
        if "decline" in self.config.replan_on:
            self._replan("decline")

    def _on_answered(self, ev: Answered) -> None:
        """Answer the open question about `task`: drop that part of the goal, or keep the task."""
        task = ev.task
        if task not in self.questions:
            open_ = ", ".join(self.questions) or "none"
            raise SessionError(f"no open question about {task!r} (open questions: {open_})")
        if not ev.drop:
            self._on_undeclined(Undeclined(t=self.now, agent=self.questions[task].agent, task=task))
            return
        self._log(ev)
        change = self._change_for(ev)
        assert change.graph is not None and change.estimate is not None
        del self.questions[task]
        for running in change.called_off:
            self._call_off(running)
        self.graph, self.estimate = change.graph, change.estimate
        self.dropped += [c for c in change.lost if c not in self.dropped]
        self._replan("goal_change")

    def _ask(self, agent: str, task: str) -> None:
        """Hold `task` and what follows it; ask whether to drop that part of the goal."""
        started = set(self.done) | {e.task for e in self.running.values()}
        tasks = blocked_by(self.graph, task, started)
        _, lost = goal_without(self.graph, self.world, tasks, set(self.done))
        reasons = [n.reason for n in self.estimate.notes if n.task == task and not n.capable]
        people = [a.id for a in self.team.agents if a.kind == "human"]
        person = "the person" if people == [agent] else f"the person {agent!r}"
        text = question_text(task, person, reasons, tasks, lost, only_serving(self.graph, tasks, started))
        self.questions[task] = Question(
            task=task, agent=agent, text=text, tasks=tuple(tasks), conditions=tuple(lost)
        )
        self._log(Asked(task=task, text=text))

    def _on_step_replan(self, ev: StepReplan) -> None:
        self._log(ev)
        self._replan(ev.reason)

    # ------------------------------------------------------------------ planning
    def _end_location(self, task: str) -> str | None:
        ptask = self.problem.find_task(task)
        return ptask.end_location if ptask is not None else None

    def world_after_running(self, but: frozenset[str] = frozenset()) -> World:
        """The world as the running tasks (`but` these, called off) will leave it: where a
        new goal is planned from."""
        world = self.world.copy()
        for task in but:
            world.busy.pop(self.graph.get(task).obj, None)
        for task in self._under_way():
            if task not in but:
                world.finish(self.graph.get(task))
        return world

    def _under_way(self) -> list[str]:
        """Tasks started and not done: those agents are doing, and processes left running
        (a pot heating on its own still holds the pot)."""
        return [*(e.task for e in self.running.values()), *self.processes]

    def _merge(self, new: TaskGraph, call_off: bool) -> tuple[TaskGraph, tuple[str, ...]]:
        """The new goal planned from the state the running tasks leave: done stays done;
        with `call_off`, also the running tasks it does not need (called off, `_unneeded`).

        What the new goal contradicts (an apple already in the bowl) is undone because the
        planner must reach its conditions (`Apple not in Bowl`) from this state. The graph
        keeps the done and running tasks (history); new steps that repeat a done one get
        the next number; a new step waits for running ones that touch its objects.
        """
        from heron.decompose.planner import plan_goal

        assert new.goal is not None
        remaining = plan_goal(new.goal, self.scene, world=self.world_after_running(), allow_empty=True)
        off: tuple[str, ...] = ()
        if call_off:
            off, remaining = self._unneeded(new, remaining)
        running = [t for t in self._under_way() if t not in off]
        kept = [t for t in self.graph.tasks if t.id in self.done or t.id in running]
        used = {t.id for t in kept}
        bases = {t.base_id for t in kept}
        names: dict[str, str] = {}
        for t in remaining.tasks:
            base = t.base_id
            if base not in bases and sum(u.base_id == base for u in remaining.tasks) == 1:
                names[t.id] = base
            else:
                n = 1 if base not in bases else 2
                while f"{base}_{n}" in used:
                    n += 1
                names[t.id] = f"{base}_{n}"
            used.add(names[t.id])
        fresh = [SubTask.parse(names[t.id]) for t in remaining.tasks]
        old = {k.id for k in kept}
        deps = [(a, b) for a, b in self.graph.deps if a in old and b in old]
        deps += [(names[a], names[b]) for a, b in remaining.deps]
        deps += self._waits_on_running(running, fresh, deps)  # repeats go in dict.fromkeys below
        tasks = (*kept, *fresh)
        return TaskGraph(tasks=tasks, deps=tuple(dict.fromkeys(deps)), goal=remaining.goal).reduced(), off

    def _unneeded(self, new: TaskGraph, remaining: TaskGraph) -> tuple[tuple[str, ...], TaskGraph]:
        """The running tasks the new goal does not need, and its plan without them.

        A task an agent is doing (not a process left running) is not needed when the new
        goal, planned from the world as if it had not started, neither does it again nor
        takes more steps than with it finished: the apple being fetched for a salad that
        is now without apple. Tried one by one, in agent order, each with those already
        called off. A step on something the new goal asks for (the tomato of a salad with
        tomato) is kept without planning again: the task planner is the costly part. A step
        whose object the plan never touches (the apple's pickup) is called off without
        planning again when the plan still runs and reaches the goal without the step. A
        step every plan from there would do again (opening the drawer the knife is in:
        `needs_step`) is kept without planning again when it and then the plan reach what
        a plan from there must (so planning without it would have found a plan, with that
        step in it).
        """
        from heron.decompose.planner import goal_conditions, needs_step, plan_goal

        assert new.goal is not None
        asked = [c for c in new.goal.conditions if not c.relation.startswith("not_")]
        wanted = {name for c in asked for name in (c.obj, c.target)}
        off: list[str] = []
        for _, ex in sorted(self.running.items()):
            step = self.graph.get(ex.task)
            if step.obj in wanted:
                continue
            world = self.world_after_running(but=frozenset([*off, ex.task]))
            untouched = all(step.obj not in t.objects() for t in remaining.tasks)
            if untouched and _reaches(remaining, world):
                off.append(ex.task)
                continue
            if needs_step(new.goal, world, step.base_id) and _reaches(
                remaining, _redone(world, step), goal_conditions(new.goal, world)
            ):
                continue
            alt = plan_goal(new.goal, self.scene, world=world, allow_empty=True)
            if len(alt.tasks) <= len(remaining.tasks) and all(t.base_id != step.base_id for t in alt.tasks):
                off.append(ex.task)
                remaining = alt
        return tuple(off), remaining

    def _waits_on_running(
        self, running: list[str], fresh: list[SubTask], deps: list[tuple[str, str]]
    ) -> list[tuple[str, str]]:
        """(running, new) pairs where the new step needs the running one finished.

        A new step touching a running step's objects waits for it; so does one whose
        preconditions only the running step brings about (a slice needs the knife a
        person is still fetching, a pickup the drawer someone is still opening): it is
        checked in the world where every running step but that one has finished and the
        new step's own new predecessors are done.
        """
        pairs = [
            (r, f.id) for r in running for f in fresh if set(self.graph.get(r).objects()) & set(f.objects())
        ]
        new_ids = {f.id for f in fresh}
        preds = {f.id: {a for a, b in deps if b == f.id and a in new_ids} for f in fresh}
        by_id = {f.id: f for f in fresh}
        order = [by_id[t] for t in TopologicalSorter(preds).static_order()]
        for r in running:
            world = self.world.copy()
            world.busy.clear()
            for other in running:
                if other != r:
                    world.finish(self.graph.get(other))
            for f in order:
                try:
                    world.check(f)
                except StepFailed:
                    pairs.append((r, f.id))
                world.finish(f)
        return list(dict.fromkeys(pairs))

    def _replan(self, trigger: str) -> None:
        """Solve the problem as of now (validated) and record the new schedule."""
        if self.deferred:
            self.pending.append(trigger)
            self._retime()
            return
        problem, hint = self.plan_request()
        self.install(trigger, solve_for(self.config, problem, hint))

    def plan_request(self) -> tuple[Problem, Schedule | None]:
        """What a re-plan solves now: the current problem (with the last plan, for the
        stability objective) and the last plan as a hint."""
        problem, previous = self.current_problem(), (self.replans[-1].schedule if self.replans else None)
        if previous is not None and previous.has_solution and self.config.stability:
            problem = problem.replace(stability=self._stability(previous, *self._people_started()))
        return problem, previous

    def _people_started(self) -> tuple[list[str], set[str]]:
        return [a.id for a in self.team.agents if a.kind == "human"], self._started()

    def _started(self) -> set[str]:
        """Tasks done, running, or left running on their own."""
        return set(self.done) | {e.task for e in self.running.values()} | set(self.processes)

    def install(self, trigger: str, schedule: Schedule) -> None:
        """Make `schedule` (solved for `plan_request()`) the plan and log the re-plan.

        Re-plans at one instant are one re-plan (two events at the same time, e.g. a late
        finish and the overrun report of another task): the later replaces the earlier,
        keeps its count, and its trigger is the combined one ('performance+goal_change'),
        as the console's queued re-plans are; its churn is against the plan before that
        instant. The log keeps both `replan` records; the later, of the same count, stands.
        """
        if not schedule.has_solution:
            open_tasks = (t.id for t in self.current_problem().open_tasks())
            if nobody := nobody_can(self.estimate, open_tasks):
                schedule = schedule.replace(reason=nobody)
            self.failures.append(f"re-plan at {self.now:.2f}s ({trigger}) failed: {schedule.reason}")
        same_instant = len(self.replans) > 1 and self.replans[-1].time == self.now
        if same_instant:
            earlier = self.replans.pop()
            trigger = "+".join(dict.fromkeys([*earlier.trigger.split("+"), *trigger.split("+")]))
        # against the last solved plan (not its live re-timing, which depends on when it was read)
        previous = self.replans[-1].schedule if self.replans else None
        people, started = self._people_started()
        self.schedule = schedule
        count = len(self.replans)
        churn = plan_churn(previous, schedule, people, started, self.declined) if previous is not None else []
        self.replans.append(Replan(self.now, trigger, count, schedule, churn))
        self._log(
            Replanned(
                trigger=trigger,
                count=count,
                status=schedule.status,
                makespan=schedule.makespan,
                solve_seconds=round(schedule.solve_seconds, 6),
            )
        )
        self._retime()
        if "stalled" in trigger.split("+") and (why := self.stalled()):
            left = next((t for t in self.graph.ids() if t not in self.done), "")
            self._stop(left, "nobody can start any remaining task, even after a re-plan: " + "; ".join(why))

    def _retime(self) -> None:
        """Shift the plan so that nothing in it lies before now, keeping who does what.

        A running task ends no earlier than now (its planned duration when it has not
        overrun); each task still to start begins no earlier than now, the end of its
        agent's previous task plus its travel, its predecessors' ends and the previous
        holder of each of its resources, nor before its agent's pause ends. Tasks never
        move earlier than planned: the solver's times are kept where they still hold.
        """
        if not self.config.retime or not self.schedule.has_solution:
            return
        ends = {e.task: e.end or e.start for e in self.done.values()}
        runs = {e.task: e for e in (*self.running.values(), *self.processes.values())}
        for ex in runs.values():
            ends[ex.task] = max(ex.start + ex.planned, self.now)
        # an agent is free after the attended part of its task (a process left running holds it not)
        last: dict[str, float] = {
            ex.agent: ends[ex.task] - self._unattended(ex.task) for ex in self.running.values()
        }
        preds: dict[str, list[str]] = {}
        for a, b in self.graph.deps:
            preds.setdefault(b, []).append(a)
        entries, moved = [], False
        for e in sorted(self.schedule.entries, key=lambda e: (e.start, e.end, e.task)):
            new = e
            if e.task in runs:
                end, agent = round(ends[e.task], 3), runs[e.task].agent
                if end > e.end or agent != e.agent:
                    new = e.replace(agent=agent, end=max(end, e.end))
            elif e.task not in self.done:
                new = self._shifted(e, last, ends, preds.get(e.task, []))
            ends[e.task] = new.end
            moved = moved or new is not e
            entries.append(new)
        if moved:
            makespan = max([e.end for e in entries] + [e.end or 0.0 for e in self.done.values()])
            self.schedule = self.schedule.replace(entries=tuple(entries), makespan=round(makespan, 3))

    def _shifted(self, e: Entry, last: dict[str, float], ends: dict[str, float], preds: list[str]) -> Entry:
        """`e` started no earlier than everything it waits for (updates `last`)."""
        try:
            res = self.problem.task(e.task).resources
        except KeyError:  # a task of the plan the estimate no longer has
            res = ()
        start = max(
            e.start,
            self.now,
            self.paused_until.get(e.agent, 0.0),
            last.get(e.agent, -math.inf) + e.travel,
            *(ends[p] for p in preds if p in ends),
            *(last.get(f"resource:{r}", -math.inf) for r in res),
        )
        end = start + (e.end - e.start)
        last[e.agent] = end - self._unattended(e.task)
        for r in res:
            last[f"resource:{r}"] = end
        return e.replace(start=round(start, 3), end=round(end, 3)) if start > e.start else e

    def _unattended(self, task: str) -> float:
        ptask = self.problem.find_task(task)
        return ptask.unattended if ptask is not None else 0.0

    def _stability(self, previous: Schedule, people: list[str], started: set[str]) -> Stability:
        """The previous plan of the tasks not yet started, for the stability objective."""
        return Stability(
            previous=tuple(
                PlannedTask(task=e.task, agent=e.agent, start=e.start)
                for e in previous.entries
                if e.task not in started
            ),
            people=tuple(people),
            tolerance=self.config.stability_tolerance,
            tolerance_seconds=self.config.stability_seconds,
        )

    def _held(self) -> set[str]:
        """Tasks waiting on an answer: a declined task nobody else can do, and what follows it."""
        return {t for q in self.questions.values() for t in q.tasks}

    def _running_now(self, ids: set[str]) -> list[RunningTask]:
        """Started tasks with their remaining time; a process left running holds no agent."""
        running = []
        for agent, ex in self.running.items():
            if ex.task in ids and ex.task not in self.done:
                remaining = max(0.001, ex.start + ex.planned - self.now)
                running.append(RunningTask(task=ex.task, agent=agent, remaining=round(remaining, 3)))
        for task, ex in self.processes.items():
            remaining = max(0.001, ex.start + ex.planned - self.now)
            running.append(
                RunningTask(task=task, agent=ex.agent, remaining=round(remaining, 3), released=True)
            )
        return running

    def current_problem(self) -> Problem:
        """The estimate's problem as of now: done, running, availability, learned durations, positions."""
        base = self.problem
        ids = {t.id for t in base.tasks}
        done = tuple(t.id for t in base.tasks if t.id in self.done)
        running = self._running_now(ids)
        tasks = []
        held = self._held()
        for t in base.tasks:
            if t.id in held:
                continue
            durations = {
                a: t.scaled(a, self.factor(a, t.id))
                for a in t.duration
                if t.id not in self.declined.get(a, set()) and (t.id, a) not in self.excluded
            }
            for run in running:  # a running task stays on its agent even if the plan thought otherwise
                if run.task == t.id and run.agent not in durations:
                    durations[run.agent] = run.remaining
            tasks.append(t.replace(duration=durations))
        done_set = set(done)
        running_ids = {r.task for r in running}
        deps = tuple(
            (a, b)
            for a, b in base.deps
            if not (b in done_set and a not in done_set)
            and not (b in running_ids and a not in done_set)
            and a not in held
            and b not in held
        )
        available = self._availability(base, {r.agent for r in running if not r.released})
        travel = {}
        for agent, table in base.travel.items():
            here = self.heading[agent][0] if agent in self.heading else self.location.get(agent)
            if here is None and not self.done and agent not in self.heading:
                travel[agent] = table
                continue
            if agent in self.running and self.running[agent].task in ids:
                here = base.task(self.running[agent].task).end_location
            from_start = (
                {loc: table.time(here, loc) for loc in table.from_start} if here else table.from_start
            )
            travel[agent] = AgentTravel(from_start=from_start, between=table.between)
        return base.replace(
            tasks=tuple(tasks),
            deps=deps,
            done=done,
            running=tuple(running),
            available_from=available,
            now=round(self.now, 3),
            travel=travel,
        )

    def _availability(self, base: Problem, busy: set[str]) -> dict[str, float | None]:
        """When each idle agent can start: the estimate's own availability (e.g. a known
        late start), a pause in progress, its arrival, whichever is later; None: never."""
        out: dict[str, float | None] = {
            a: v for a, v in base.available_from.items() if v is None or v > self.now
        }
        arrivals = {a: at for a, (_, at) in self.heading.items()}
        for agent, until in [*self.paused_until.items(), *arrivals.items()]:
            if until > self.now:  # a pause in progress; an agent on its way is free on arrival
                prev = out.get(agent, 0.0)
                out[agent] = None if prev is None else max(self.now, until, prev)
        return {a: v for a, v in out.items() if a not in busy}

    # ------------------------------------------------------------------ results
    def results(self) -> dict:
        """The paper's FINAL RESULTS fields, plus the checklist view."""
        scored = self.scored_graph or self.graph
        final = scored.ids()
        completed = [t for t in final if t in self.done]
        unmet = self.world.unmet(scored.goal)
        checklist = len(completed) == len(final)
        flaws = self.failures or self.violations or unmet or self.questions or self.dropped
        success = checklist and not flaws
        return {
            "success": success,
            "final_makespan": max((e.end or 0.0 for e in self.done.values()), default=0.0),
            "replanning_count": len(self.replans) - 1,
            "transport_rate": len(completed) / len(final) if final else 1.0,
            "balance": _ratio(*(sum(self.kind(e.agent) == k for e in self.done.values()) for k in KINDS)),
            "total_steps": len(self.done),
            "balance_time": _ratio(*(self.busy_time(k) for k in KINDS)),
            "primitive_steps": sum(primitive_count(SubTask.parse(t)) for t in self.done),
            "goal_changed": self.goal_changed(),
            "first_goal": self.initial_graph.goal.utterance if self.initial_graph.goal else "",
            "goal": self.goal_text(),
            "checklist_complete": checklist,
            "goal_met": not unmet,
            "unmet_conditions": unmet,
            "failures": list(self.failures),
            "execution_failures": list(self.execution_failures),
            "violations": list(self.violations),
            "declined": sorted([a, t] for a, tasks in self.declined.items() for t in tasks),
            "questions": [q.text for q in self.questions.values()],
            "dropped_conditions": list(self.dropped),
            "called_off": [
                [e.agent, e.task, round(e.start, 3), round(e.end or e.start, 3)] for e in self.called_off
            ],
            "estimates": self.estimation_records(),
            "churn": [
                {
                    "trigger": r.trigger,
                    "moved": sum(c.moved for c in r.churn),
                    "reordered": sum(c.reordered for c in r.churn),
                    "next_shift": sum(c.next_shift or 0.0 for c in r.churn),
                }
                for r in self.replans[1:]
            ],
        }

    def goal_changed(self) -> bool:
        """Whether the goal was changed: re-planned for (a console's re-plan may serve
        several triggers, 'performance+goal_change'), or, by a method that ignores goal
        changes, only scored on (`scored_graph`: such a method then fails the trial)."""
        return self.scored_graph is not None or any(
            "goal_change" in r.trigger.split("+") for r in self.replans
        )

    def goal_text(self) -> str:
        """The goal now, for people: the first instruction while the goal is the one it
        asked for, else what the changed goal asks for (`GoalSpec.words`)."""
        goal, first = (self.scored_graph or self.graph).goal, self.initial_graph.goal
        if goal is None:
            return ""
        if first is not None and set(goal.conditions) == set(first.conditions):
            return first.utterance
        return goal.words()

    def estimation_records(self) -> list[list]:
        """Per done task: [agent, its n-th task, estimate at t=0, estimate at its start, actual]."""
        out: list[list] = []
        seen: dict[str, int] = {}
        for ex in sorted(self.done.values(), key=lambda e: (e.start, e.agent)):
            n = seen[ex.agent] = seen.get(ex.agent, 0) + 1
            out.append([ex.agent, n, self.initial.get((ex.task, ex.agent)), ex.estimate, ex.actual])
        return out

    def _log(self, event: Event) -> None:
        """Record an event at the session's clock."""
        self.events.append(event.model_copy(update={"t": self.now}))


def _redone(world: World, step: SubTask) -> World | None:
    """`world` after `step` done again from it, or None when it cannot be."""
    after = world.copy()
    try:
        after.check(step)
    except StepFailed:
        return None
    after.finish(step)
    return after


def _reaches(
    graph: TaskGraph, world: World | None, conditions: tuple[Condition, ...] | None = None
) -> bool:
    """Whether `graph` runs in `world` (left as it is; None: no world) and meets `conditions`
    (default: its goal's)."""
    from heron.decompose.planner import PlanningError, verify

    if world is None:
        return False
    if conditions is None:
        conditions = graph.goal.conditions if graph.goal else ()
    try:
        verify(graph, world.copy(), conditions)
    except PlanningError:
        return False
    return True


#: Answers of deterministic solvers (those with reproducible settings) to problems this
#: process has already solved: a benchmark worker meets the same t = 0 problem in every
#: trial of a task, and the same input gives the same answer, so it is solved once.
_SOLVED: OrderedDict[tuple, Schedule] = OrderedDict()
_SOLVED_SIZE = 256


def solve_for(config: SessionConfig, problem: Problem, hint: Schedule | None) -> Schedule:
    """One re-plan as the Session solves it: validated, reproducible; never raises for a bad
    schedule (an invalid one is never executed). A plain function, so worker processes run it."""
    try:
        entry = SCHEDULERS.entry(config.solver)
        key = None
        if entry.reproducible:
            key = (
                config.solver,
                repr(entry),
                config.time_limit,
                repr(sorted(config.solver_options.items())),
                problem.model_dump_json(),
                hint.model_dump_json() if hint is not None else "",
            )
            if key in _SOLVED:
                _SOLVED.move_to_end(key)
                return _SOLVED[key]
        schedule = solve(
            problem,
            solver=config.solver,
            time_limit=config.time_limit,
            hint=hint,
            options=config.solver_options,
            reproducible=True,
        )
    except ScheduleError as exc:
        return Schedule(status="UNKNOWN", solver=config.solver, reason=str(exc))
    if key is not None:
        _SOLVED[key] = schedule
        while len(_SOLVED) > _SOLVED_SIZE:
            _SOLVED.popitem(last=False)
    return schedule


KINDS = ("human", "robot")


@lru_cache(maxsize=4096)
def verb_of(task: str) -> str:
    """The verb of a sub-task id (parsed once: every re-plan asks for each task's factor)."""
    return SubTask.parse(task).verb


def _ratio(a: float, b: float) -> float:
    """min / max of the two sides' work (the paper's Balance); 0 when either side did nothing."""
    return min(a, b) / max(a, b) if max(a, b) > 0 else 0.0
