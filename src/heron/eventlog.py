"""The event log: a versioned JSON-lines file of one session (header, events, final results).

Line 1 is the header: `{"type": "header", "version": LOG_VERSION, ...}` with what is
needed to rebuild the session (goal, scene, team, config, graph). Then every event
the session logged, one JSON object per line (see `heron.events`), then a `final`
line with the results. Logs written before versioning (no `version` key) are read as
version 1: their events have the same shape; step-wise re-plans were not logged then.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from heron.errors import InputFileError
from heron.events import Event, EventError, parse_event
from heron.io import check_depth, read_text_file, write_atomic

if TYPE_CHECKING:
    from heron.session import Session

#: The log format this HERON writes; it reads every version from 1 up to this one.
LOG_VERSION = 2


def write_log(session: Session, path: str | Path, header: dict[str, Any]) -> None:
    """Header (what is needed to rebuild the session), every event, then the results.

    Written atomically (`heron.io.write_atomic`: temp file, fsync, rename), so a crash
    never leaves a half-written log behind.
    """
    lines = [{"type": "header", "version": LOG_VERSION, **header}]
    lines += [e.to_dict() for e in session.events]
    lines.append({"type": "final", **session.results()})
    write_atomic(path, "".join(json.dumps(line) + "\n" for line in lines))


def read_log(path: str | Path) -> tuple[dict[str, Any], list[Event], dict[str, Any]]:
    """The header, the events and the final results of a log file, every line checked.

    A log must end with its `final` line: one without it ended early (a crash, a cut
    file) and is refused rather than replayed as if it were a whole run. Events must be
    in time order; a second header means two logs were joined.
    """
    where = str(path)
    try:
        text = read_text_file(path, "event log")
    except InputFileError as exc:
        raise EventError(str(exc)) from None
    if _is_thor_export(text):
        raise EventError(f"{where} is an AI2-THOR export, not an event log: play it with `heron replay-thor`")
    records = [(n, _record(where, n, line)) for n, line in enumerate(text.splitlines(), 1) if line.strip()]
    if not records or records[0][1].get("type") != "header":
        raise EventError(f"{where}: not a HERON event log (no header line)")
    header = records[0][1]
    check_version(header, where)
    last_number, last = records[-1]
    if last.get("type") != "final":
        raise EventError(
            f"{where} ends early at line {last_number}: no final results line, so the run was cut off "
            "(a crash or a truncated file); it cannot be replayed as a whole run"
        )
    events: list[Event] = []
    for number, data in records[1:-1]:
        if data.get("type") in ("header", "final"):
            raise EventError(f"{where}, line {number}: a second {data['type']} line; logs were joined")
        event = parse_event(data, where=f"{where}, line {number}")
        if events and event.t < events[-1].t:
            raise EventError(
                f"{where}, line {number}: {event.type} at t={event.t:g} s comes before the previous "
                f"event (t={events[-1].t:g} s); events must be in time order"
            )
        events.append(event)
    return header, events, last


def _is_thor_export(text: str) -> bool:
    """Is the whole file one JSON object of `heron export`'s format (however it is laid out)?"""
    if not text.lstrip().startswith("{"):
        return False
    try:
        data = json.loads(text)  # a log of several lines stops at its second: "Extra data"
    except (json.JSONDecodeError, RecursionError):
        return False
    return isinstance(data, dict) and data.get("format") == "heron-ai2thor"


def _record(where: str, number: int, line: str) -> dict[str, Any]:
    """One line of a log as a JSON object; a damaged line is an error naming it."""
    try:
        data = json.loads(line)
    except json.JSONDecodeError as exc:
        raise EventError(
            f"{where}, line {number}: not valid JSON (column {exc.colno}: {exc.msg}); "
            "the file is damaged or cut"
        ) from None
    except RecursionError:
        raise EventError(f"{where}, line {number}: nested too deeply") from None
    if not isinstance(data, dict):
        raise EventError(f"{where}, line {number}: not a JSON object")
    try:
        check_depth(data, f"{where}, line {number}")
    except InputFileError as exc:
        raise EventError(str(exc)) from None
    return data


def check_version(header: dict[str, Any], where: str) -> int:
    """The header's log version; refuse (naming both versions) one this HERON cannot read."""
    version = header.get("version", 1)
    if not isinstance(version, int) or isinstance(version, bool) or version < 1:
        raise EventError(f"{where}: log version {version!r} is not a positive integer")
    if version > LOG_VERSION:
        raise EventError(
            f"{where}: log version {version} was written by a newer HERON; this one reads versions "
            f"1 to {LOG_VERSION}: upgrade heron-hrc to replay it"
        )
    return version
