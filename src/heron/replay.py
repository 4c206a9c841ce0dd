"""Replay: rebuild a session from its event log by applying the same input events again."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from heron.agents import Team
from heron.errors import HeronError
from heron.eventlog import read_log
from heron.events import INPUT_CLASSES, Done, Event, EventError, Started, parse_event
from heron.io import format_validation_error, printable
from heron.session import Session, SessionConfig
from heron.tasks import GoalSpec, TaskGraph


def replay(log: str | Path) -> tuple[Session, dict[str, Any], dict[str, Any]]:
    """Re-run a logged session; returns (session, header, the logged final results).

    Every problem (a damaged line, a header that cannot rebuild the session, an event
    that does not fit the session as rebuilt so far) is an `EventError` naming the file.
    """
    session, header, _, final = _rerun(log)
    return session, header, final


def check(log: str | Path) -> tuple[Session, dict[str, Any], str | None]:
    """Re-run a logged session and say where it differs from the log (None: nowhere).

    The final results first, then every line between (a re-plan removed or edited);
    solve times are the machine's, not the run's, and are not compared.
    """
    session, header, events, final = _rerun(log)
    now = session.results()
    differ = [k for k in now if now[k] != final.get(k)]
    if differ:
        first = differ[0]
        return session, header, (
            f"in {', '.join(differ)} (e.g. {first}: replayed {_short(now[first])}, "
            f"logged {_short(final.get(first))})"
        )
    replayed, written = ([e.to_dict() for e in evs] for evs in (session.events, events))
    for record in (*replayed, *written):
        record.pop("solve_seconds", None)
    if replayed == written:
        return session, header, None
    n = next((i for i, (a, b) in enumerate(zip(replayed, written, strict=False)) if a != b), None)
    if n is None:
        return session, header, f"in length: {len(replayed)} events replayed, {len(written)} logged"
    return session, header, f"at line {n + 2}: replayed {_short(replayed[n])}, logged {_short(written[n])}"


def _short(value: object, width: int = 80) -> str:
    text = printable(json.dumps(value, default=str))
    return text if len(text) <= width else text[: width - 1] + "…"


def _rerun(log: str | Path) -> tuple[Session, dict[str, Any], list[Event], dict[str, Any]]:
    """The session rebuilt from the log's header and input events, with what the log holds."""
    header, events, final = read_log(log)
    try:
        session = session_from_header(header)
    except ValidationError as exc:
        raise EventError(format_validation_error(exc, f"{log}: the header is invalid")) from None
    except EventError as exc:
        raise EventError(f"{log}: {exc}") from None
    except HeronError as exc:
        raise EventError(f"{log}: the header cannot rebuild the session: {exc}") from None
    for event in events:
        if isinstance(event, INPUT_CLASSES):
            check_fits(session, event, str(log))
            try:
                session.apply(event)
            except HeronError as exc:
                raise EventError(f"{log}: {event.type} at t={event.t:g} s: {exc}") from None
            except ValidationError as exc:  # the event drives the session to an invalid problem
                what = f"{log}: {event.type} at t={event.t:g} s leaves an invalid plan"
                raise EventError(format_validation_error(exc, what)) from None
    return session, header, events, final


def check_fits(session: Session, event: Event, where: str) -> None:
    """An input event must name a team member; a start or done must match what is running."""
    agent = getattr(event, "agent", None)
    at = f"{where}: {event.type} at t={event.t:g} s"
    team = [a.id for a in session.team.agents]
    if agent is not None and agent not in team:
        raise EventError(f"{at}: unknown agent {agent!r}; the team has {', '.join(team)}")
    if isinstance(event, Started):
        if event.task not in session.graph.ids():
            raise EventError(f"{at}: task {event.task!r} is not in the session's task graph")
        if agent in session.running:
            raise EventError(f"{at}: {agent} starts {event.task!r} while still running a task")
    process = isinstance(event, Done) and event.task is not None and event.task in session.processes
    if isinstance(event, Done) and agent not in session.running and not process:
        raise EventError(f"{at}: {agent} finishes a task it never started")


def apply_all(session: Session, events: Iterable[Event | dict[str, Any]]) -> None:
    """Apply the input events among `events` (records are skipped: the Session re-creates them)."""
    for event in events:
        typed = parse_event(event) if isinstance(event, dict) else event
        if isinstance(typed, INPUT_CLASSES):
            session.apply(typed)


def _factor(entry: Any) -> bool:
    """A robot_calibration entry: [robot, verb, a finite positive number]."""
    ok = isinstance(entry, list) and len(entry) == 3 and all(isinstance(x, str) for x in entry[:2])
    value = entry[2] if ok else None
    return isinstance(value, int | float) and not isinstance(value, bool) and 0 < value < math.inf


def session_from_header(header: dict[str, Any]) -> Session:
    """A fresh Session as a log header describes it (scene, team, graph, config, learner priors)."""
    from heron.api import resolve_scene
    from heron.estimate import ESTIMATORS, Estimator
    from heron.learning import Gaussian, HierarchicalLearner, NullLearner

    missing = [k for k in ("scene", "team", "graph", "config") if k not in header]
    if missing:
        raise EventError(f"the log header lacks {', '.join(missing)}; it cannot rebuild the session")
    kinds = {"scene": str, "team": dict, "graph": dict, "config": dict}
    wrong = [f"{k!r} must be a {t.__name__}" for k, t in kinds.items() if not isinstance(header[k], t)]
    graph_lists = [k for k in ("tasks", "dependencies") if not isinstance(header["graph"].get(k), list)]
    if wrong or graph_lists:
        problems = wrong + [f"graph.{k} must be a list" for k in graph_lists]
        raise EventError(f"the log header is damaged: {'; '.join(problems)}")
    calibration = header.get("robot_calibration", [])
    if not isinstance(calibration, list) or not all(_factor(entry) for entry in calibration):
        raise EventError("the log header's robot_calibration must be [robot, verb, factor] entries")
    scene = resolve_scene(header["scene"])
    team = Team.model_validate(header["team"])
    graph_data = header["graph"]
    graph = TaskGraph.from_names(graph_data["tasks"], graph_data["dependencies"])
    if graph_data.get("goal"):
        graph = graph.replace(goal=GoalSpec.model_validate(graph_data["goal"]))
    spec = header.get("estimator") or {"name": "physics", "options": {}}  # version 1: always physics
    if not (
        isinstance(spec, dict)
        and isinstance(spec.get("name"), str)
        and isinstance(spec.get("options", {}), dict)
    ):
        raise EventError('the log header\'s estimator must be {"name": <registered name>, "options": {...}}')
    if not isinstance(header.get("priors", {}), dict):
        raise EventError("the log header's priors must be an object of learned factors by name")
    estimator: Estimator = ESTIMATORS.create(spec["name"], **spec.get("options", {}))
    if header.get("robot_calibration"):
        raise EventError(
            "this log was written with the per-trial robot calibration, which HERON no longer has "
            "(durations are learned: heron.learning); replay it with the HERON version that wrote it"
        )
    priors = {name: Gaussian.model_validate(g) for name, g in header.get("priors", {}).items()}
    return Session(
        scene=scene,
        team=team,
        graph=graph,
        config=SessionConfig.model_validate(header["config"]),
        estimator=estimator,
        learner=NullLearner()
        if header.get("learner") == "none"
        else HierarchicalLearner.for_team(team, priors),
    )
