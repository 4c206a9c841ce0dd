"""The events of a collaboration run: one typed, validated model per kind.

Input events come from outside the Session (a person, a robot, the simulator, the
console) and are what `Session.apply` consumes and what replay feeds back; record
events are written by the Session itself (its start, a failed step, a re-plan) so the
log tells the whole story. On the wire and in the log every event is one JSON object
whose `type` field names its kind (the names of the first, unversioned logs).

To add an event kind: define its model here, add it to `InputEvent` (or
`RecordEvent`), and give the Session a handler in `Session._handlers`.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field, TypeAdapter, ValidationError

from heron.errors import HeronError
from heron.io import format_validation_error
from heron.limits import env_name, limit
from heron.model import Frozen


def _within_limit(seconds: float) -> float:
    """A time no larger than the size limit every Problem has (HERON_MAX_SECONDS)."""
    most = limit("max_seconds")
    if seconds > most:
        raise ValueError(
            f"{seconds:g} s is over the limit of {most:g} s; raise {env_name('max_seconds')} if it is right"
        )
    return seconds


Seconds = Annotated[float, Field(ge=0, allow_inf_nan=False), AfterValidator(_within_limit)]


class EventError(HeronError):
    """An event (posted, streamed or read from a log) is malformed or of an unknown kind."""


class _Event(Frozen):
    """What every event has: the session time it happened at, in seconds."""

    t: Seconds = 0.0

    def to_dict(self) -> dict[str, Any]:
        """The event as its JSON object (`type` first), as the log and the console store it."""
        return self.model_dump(mode="json")


# ---------------------------------------------------------------- input events
class Started(_Event):
    """`agent` begins `task` (after `travel` seconds of driving to it)."""

    type: Literal["task_started"] = "task_started"
    task: str
    agent: str
    travel: Seconds = 0.0


class Incapable(_Event):
    """`task` cannot be done by `agent` at all (found out when it tried)."""

    type: Literal["task_incapable"] = "task_incapable"
    task: str
    agent: str
    reason: str


class ExecutionFailed(_Event):
    """A robot executor reported that `agent` failed `task` (the Session re-plans it elsewhere)."""

    type: Literal["execution_failed"] = "execution_failed"
    task: str
    agent: str
    reason: str


class Done(_Event):
    """`agent` finished its running task (`paused`: seconds of pause inside it); robots too."""

    type: Literal["task_done"] = "task_done"
    agent: str
    task: str | None = None
    paused: Seconds = 0.0


class Progress(_Event):
    """xi1: the person says their current (or last) task takes `implied_total` seconds in all."""

    type: Literal["progress"] = "progress"
    agent: str
    implied_total: Seconds


class Pause(_Event):
    """xi2: the person stops for `duration` seconds."""

    type: Literal["pause"] = "pause"
    agent: str
    duration: Seconds


class Resume(_Event):
    """The person is back (possibly before the pause was up)."""

    type: Literal["resume"] = "resume"
    agent: str


class Utterance(_Event):
    """xi3: a new instruction."""

    type: Literal["utterance"] = "utterance"
    text: str


class Declined(_Event):
    """A person will not do `task` (they said "not me"): it leaves them for the session."""

    type: Literal["task_declined"] = "task_declined"
    task: str
    agent: str


class Undeclined(_Event):
    """A person takes a declined task back."""

    type: Literal["task_undeclined"] = "task_undeclined"
    task: str
    agent: str


class Answered(_Event):
    """The answer to the Session's question about `task`: drop that part of the goal, or keep it."""

    type: Literal["question_answered"] = "question_answered"
    task: str
    drop: bool


class Released(_Event):
    """`agent` leaves `task` running on its own (an unattended process, e.g. a pot boiling)
    and is free for other work; the task ends with a `task_done` naming it."""

    type: Literal["task_released"] = "task_released"
    task: str
    agent: str


class Departed(_Event):
    """`agent` sets off toward `task`'s start, arriving after `travel` seconds: a re-plan
    meanwhile plans it from there, free at its arrival (it may then be given other work)."""

    type: Literal["agent_departed"] = "agent_departed"
    task: str
    agent: str
    travel: Seconds = 0.0


class StepReplan(_Event):
    """Re-decide now: step-wise policies re-plan after every step (`step`); a live driver
    asks when nobody can start anything although tasks are left (`stalled`)."""

    type: Literal["step_replan"] = "step_replan"
    reason: Literal["step", "stalled"] = "step"


# ---------------------------------------------------------------- record events
class SessionStarted(_Event):
    """The Session began with this goal and these sub-tasks."""

    type: Literal["session_start"] = "session_start"
    goal: str
    tasks: tuple[str, ...]


class Failed(_Event):
    """A step failed in the world model (its precondition did not hold)."""

    type: Literal["task_failed"] = "task_failed"
    task: str
    agent: str
    reason: str


class CalledOff(_Event):
    """A goal change called off a running task the new goal does not need."""

    type: Literal["task_called_off"] = "task_called_off"
    task: str
    agent: str
    reason: str


class Stopped(_Event):
    """The Session stopped: a task failed and nobody else can do it."""

    type: Literal["stopped"] = "stopped"
    reason: str


class Asked(_Event):
    """The Session asks whether to drop a task nobody can do (and what waits on it)."""

    type: Literal["question"] = "question"
    task: str
    text: str


class Replanned(_Event):
    """The Session computed a new schedule."""

    type: Literal["replan"] = "replan"
    trigger: str
    count: int
    status: str
    makespan: float | None = None
    solve_seconds: float = 0.0


InputEvent = Annotated[
    Started
    | Incapable
    | ExecutionFailed
    | Done
    | Progress
    | Pause
    | Resume
    | Utterance
    | StepReplan
    | Declined
    | Undeclined
    | Answered
    | Released
    | Departed,
    Field(discriminator="type"),
]
RecordEvent = Annotated[
    SessionStarted | Failed | CalledOff | Stopped | Asked | Replanned, Field(discriminator="type")
]
Event = Annotated[
    Started
    | Incapable
    | ExecutionFailed
    | Done
    | Progress
    | Pause
    | Resume
    | Utterance
    | StepReplan
    | Declined
    | Undeclined
    | Answered
    | Released
    | Departed
    | SessionStarted
    | Failed
    | CalledOff
    | Stopped
    | Asked
    | Replanned,
    Field(discriminator="type"),
]

_INPUT: TypeAdapter[InputEvent] = TypeAdapter(InputEvent)
_ANY: TypeAdapter[Event] = TypeAdapter(Event)

#: The input event classes (what a driver may send a Session) and their `type` names.
INPUT_CLASSES: tuple[type[_Event], ...] = (
    Started,
    Incapable,
    ExecutionFailed,
    Done,
    Progress,
    Pause,
    Resume,
    Utterance,
    StepReplan,
    Declined,
    Undeclined,
    Answered,
    Released,
    Departed,
)
INPUT_TYPES: tuple[str, ...] = tuple(cls.model_fields["type"].default for cls in INPUT_CLASSES)


def parse_event(data: Any, where: str = "event") -> Event:
    """Validate one event object (input or record); `EventError` names what is wrong."""
    try:
        return _ANY.validate_python(data)
    except ValidationError as exc:
        raise EventError(_message(exc, data, where, _KNOWN)) from None


def parse_input(data: Any, where: str = "event") -> InputEvent:
    """Validate one input event (what a driver may send a Session)."""
    try:
        return _INPUT.validate_python(data)
    except ValidationError as exc:
        raise EventError(_message(exc, data, where, INPUT_TYPES)) from None


def _message(exc: ValidationError, data: Any, where: str, known: tuple[str, ...]) -> str:
    kind = data.get("type") if isinstance(data, dict) else None
    if kind in _KNOWN and kind not in known:
        return f"{where}: {kind!r} is a record the Session writes, not an input; inputs: {', '.join(known)}"
    if kind is not None and kind not in known:
        return f"{where}: unknown event type {kind!r}; known: {', '.join(known)}"
    return format_validation_error(exc, f"{where} ({kind or 'no type'})")


_KNOWN = (*INPUT_TYPES, "session_start", "task_failed", "task_called_off", "stopped", "question", "replan")
