"""A human-readable trace of a session in the layout of the paper's logs (Appendix G)."""

from __future__ import annotations

import json

from heron.events import Answered, Declined, Event, Pause, Progress, Utterance
from heron.session import CALLED_OFF_WHY, Executed, Replan, Session

BAR = "=" * 45
RESULT_KEYS = ("success", "final_makespan", "replanning_count", "transport_rate", "balance", "total_steps")


def format_trace(session: Session, goal: str) -> str:
    """The whole run: each plan, the human's ground truth under it, the interrupts, the results."""
    out = [BAR, "STARTING NEW EXPERIMENT", f"Goal: {goal!r}", BAR, "", "--- Initial Plan & Ground Truth ---"]
    done_by_time = sorted(session.done.values(), key=lambda e: e.end or 0.0)
    humans = [e for e in done_by_time if session.kind(e.agent) == "human"]
    plans = session.replans
    for i, rp in enumerate(plans):
        until = plans[i + 1].time if i + 1 < len(plans) else float("inf")
        if i > 0:
            out += ["", *_interrupt(rp, _cause(session.events, rp))]
            if rp.trigger == "goal_change":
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


#: The person's events that may cause a re-plan of each trigger (the last one at its time wins).
_CAUSES: dict[str, tuple[type, ...]] = {
    "decline": (Declined,),
    "goal_change": (Utterance, Answered),
    "pause": (Pause,),
    "performance": (Progress,),
}


def _cause(events: list[Event], rp: Replan) -> Event | None:
    """The last person's event of the kind that causes `rp`'s trigger, at or before its time."""
    kinds = _CAUSES.get(rp.trigger, (Pause, Utterance, Progress))
    return next((e for e in reversed(events) if isinstance(e, kinds) and e.t <= rp.time + 1e-9), None)


def _interrupt(rp: Replan, cause: Event | None) -> list[str]:
    at = f"[SimManager @ t={rp.time:.2f}s]"
    if isinstance(cause, Declined) and rp.trigger == "decline":
        return [f"{at} Event: 'task_declined'", f">>> INTERRUPT: {cause.agent} declined {cause.task}."]
    if isinstance(cause, Answered):
        answer = "drop that part of the goal" if cause.drop else "keep it"
        return [f"{at} Event: 'question_answered'", f">>> INTERRUPT: about {cause.task}: {answer}."]
    if rp.trigger == "goal_change" and cause is not None:
        text = cause.text if isinstance(cause, Utterance) else ""
        return [
            f"{at} Event: 'human_interrupt_goal_change'",
            f">>> INTERRUPT: Human requested a goal change: {text!r}",
        ]
    if rp.trigger == "pause" and cause is not None:
        duration = cause.duration if isinstance(cause, Pause) else 0.0
        return [f"{at} Event: 'human_interrupt_pause'", f">>> INTERRUPT: Human paused for {duration:.2f}s."]
    if rp.trigger == "performance":
        return [
            f"{at} Event: 'task_planned_end (robot)'",
            ">>> INTERRUPT: Human performance deviation detected.",
        ]
    return [f"{at} Event: {rp.trigger!r}"]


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
