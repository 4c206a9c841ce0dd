"""A human-readable trace of a session in the layout of the paper's logs (Appendix G)."""

from __future__ import annotations

import json

from heron.events import (
    INPUT_CLASSES,
    Answered,
    Declined,
    Departed,
    Done,
    Event,
    ExecutionFailed,
    Pause,
    Progress,
    Replanned,
    Resume,
    Started,
    Utterance,
)
from heron.session import CALLED_OFF_WHY, Executed, Replan, Session

BAR = "=" * 45
RESULT_KEYS = ("success", "final_makespan", "replanning_count", "transport_rate", "balance", "total_steps")


def format_trace(session: Session, goal: str) -> str:
    """The whole run: each plan, the human's ground truth under it, the interrupts, the results."""
    out = [BAR, "STARTING NEW EXPERIMENT", f"Goal: {goal!r}", BAR, "", "--- Initial Plan & Ground Truth ---"]
    done_by_time = sorted(session.done.values(), key=lambda e: e.end or 0.0)
    humans = [e for e in done_by_time if session.kind(e.agent) == "human"]
    plans = session.replans
    causes = _causes(session)
    for i, rp in enumerate(plans):
        until = plans[i + 1].time if i + 1 < len(plans) else float("inf")
        if i > 0:
            out += ["", *_interrupt(session, rp, causes.get(rp.count, []))]
            if "goal_change" in rp.trigger.split("+"):
                out += [
                    f">>> {e.agent} stops {e.task}: {CALLED_OFF_WHY}."
                    for e in session.called_off
                    if abs((e.end or 0.0) - rp.time) < 1e-9
                ]
            out.append(f"--- Triggering Dynamic Re-planning (Count: {rp.count}) ---")
        out += _schedule_block(rp, [e for e in humans if rp.time <= e.start < until])
    out += [f"!!! FAILED: {failure}" for failure in session.failures]
    out += [f"!!! DROPPED from the goal (declined, nobody else can do it): {c}" for c in session.dropped]
    out += ["", BAR, "EXPERIMENT FINISHED", BAR, "--- FINAL RESULTS ---"]
    res = session.results()
    shown = {k: round(res[k], 2) if isinstance(res[k], float) else res[k] for k in RESULT_KEYS}
    out.append(json.dumps(shown, indent=2))  # the trace's 2 decimals; --json gives every digit
    return "\n".join(out)


def _causes(session: Session) -> dict[int, list[tuple[Event, str]]]:
    """The input event that caused each re-plan, by count: a handler logs its event and
    then re-plans, so it is the last input event before the `replan` record. Re-plans at
    one instant are one (`Session.install`): their records share the count, and each
    record's cause is listed, with the trigger it had."""
    out: dict[int, list[tuple[Event, str]]] = {}
    last: Event | None = None
    for event in session.events:
        if isinstance(event, Replanned):
            if last is not None and event.count > 0:
                out.setdefault(event.count, []).append((last, event.trigger))
        elif isinstance(event, INPUT_CLASSES) and not isinstance(event, Departed):
            last = event
    return out


def _task_of(session: Session, agent: str, t: float) -> str:
    """The task `agent` was running (or had just ended) at `t`."""
    runs = [e for e in (*session.done.values(), *session.called_off) if e.agent == agent and e.start <= t]
    return max(runs, key=lambda e: e.start).task if runs else "?"


def _interrupt(session: Session, rp: Replan, causes: list[tuple[Event, str]]) -> list[str]:
    """The paper's event and interrupt lines for each cause of a re-plan."""
    at = f"[SimManager @ t={rp.time:.2f}s]"
    return [line for cause, why in causes for line in _one_interrupt(session, at, cause, why)] or [
        f"{at} Event: {rp.trigger!r}"
    ]


def _one_interrupt(session: Session, at: str, cause: Event, trigger: str) -> list[str]:  # noqa: C901 (one line pair per kind)
    if isinstance(cause, Declined):
        return [f"{at} Event: 'task_declined'", f">>> INTERRUPT: {cause.agent} declined {cause.task}."]
    if isinstance(cause, Answered):
        answer = "drop that part of the goal" if cause.drop else "keep it"
        return [f"{at} Event: 'question_answered'", f">>> INTERRUPT: about {cause.task}: {answer}."]
    if isinstance(cause, Utterance):
        return [
            f"{at} Event: 'human_interrupt_goal_change'",
            f">>> INTERRUPT: Human requested a goal change: {cause.text!r}",
        ]
    if isinstance(cause, Pause):
        return [
            f"{at} Event: 'human_interrupt_pause'",
            f">>> INTERRUPT: Human paused for {cause.duration:.2f}s.",
        ]
    if isinstance(cause, Resume):
        return [
            f"{at} Event: 'human_resume'",
            f">>> INTERRUPT: {cause.agent} is back before the pause ended.",
        ]
    if isinstance(cause, Done):
        return _done_interrupt(session, at, cause)
    if isinstance(cause, Progress):
        task = _task_of(session, cause.agent, cause.t)
        said = (
            f">>> INTERRUPT: Human performance deviation detected: {task} takes "
            f"{cause.implied_total:.2f}s in all."
        )
        prev = _previous_input(session, cause)
        if isinstance(prev, Done) and session.kind(prev.agent) == "robot" and prev.t == cause.t:
            # the simulator's xi1 check: at a robot's task end the person says how long theirs takes
            return [f"{at} Event: 'task_planned_end (robot)' on Task: '{prev.task}'", said]
        return [f"{at} Event: 'progress_report ({session.kind(cause.agent)})' on Task: '{task}'", said]
    if isinstance(cause, Started):
        why = "taking back a decline" if trigger == "decline" else "planned for another agent"
        return [
            f"{at} Event: 'task_started ({session.kind(cause.agent)})' on Task: '{cause.task}'",
            f">>> INTERRUPT: {cause.agent} started {cause.task}, {why}.",
        ]
    if isinstance(cause, ExecutionFailed):
        return [
            f"{at} Event: 'execution_failed ({cause.agent})' on Task: '{cause.task}'",
            f">>> INTERRUPT: {cause.reason}",
        ]
    return [f"{at} Event: {trigger!r}"]


def _previous_input(session: Session, event: Event) -> Event | None:
    """The input event logged just before `event` (records and departures skipped)."""
    events = session.events
    i = next(i for i, e in enumerate(events) if e is event)
    return next(
        (e for e in reversed(events[:i]) if isinstance(e, INPUT_CLASSES) and not isinstance(e, Departed)),
        None,
    )


def _done_interrupt(session: Session, at: str, cause: Done) -> list[str]:
    """A task that ended off its plan: whose, which, and by how much."""
    kind = session.kind(cause.agent)
    ex = session.done.get(cause.task or "")
    if ex is None or ex.released is not None:  # an unattended process (a pot boiling) ended
        return [
            f"{at} Event: 'process_end' on Task: '{cause.task}'",
            ">>> INTERRUPT: what it showed moves the plan.",
        ]
    took = f": {ex.task} took {ex.actual:.2f}s, planned {ex.planned - ex.paused:.2f}s"
    return [
        f"{at} Event: 'task_end ({kind})' on Task: '{cause.task}'",
        f">>> INTERRUPT: {kind.capitalize()} performance deviation detected{took}.",
    ]


def _schedule_block(rp: Replan, humans: list[Executed]) -> list[str]:
    """One plan and what the human really did while it was in force."""
    s = rp.schedule
    if not s.has_solution:
        return [f"[Optimizer] No schedule (Status: {s.status}): {s.reason}"]
    lines = [
        f"[Optimizer] Solution found (Status: {s.status}).",
        f"--- Optimal Schedule (from t={rp.time:.2f}s, Makespan: {s.makespan:.2f}s) ---",
    ]
    lines += [
        f"- {e.task} | {e.agent} | {e.start:.2f} → {e.end:.2f}"
        for e in sorted(s.entries, key=lambda e: (e.start, e.task))
    ]
    if humans:
        lines += ["", "--- Human's Ground Truth Behavior ---"]
        lines += [
            f"- Task: {e.task} | Planned: {e.planned:.2f}s | Actual (GT): {(e.end or 0) - e.start:.2f}s "
            f"| Actual End: {e.end:.2f}s"
            for e in humans
        ]
    return lines
