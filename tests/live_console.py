"""A live console session for tests that drive `LiveSession` in-process (no HTTP)."""

from __future__ import annotations

import asyncio
import time
from pathlib import Path
from typing import Any

from heron.server.live import LiveSession
from heron.server.store import EventStore

SALAD = {"goal": "make a salad", "scene": "FloorPlan1"}


def salad_console(tmp_path: Path, **options: Any) -> LiveSession:
    """A new salad session in FloorPlan1 with an event store of its own (`options`: LiveSession's)."""
    store = EventStore(tmp_path / "console.db")
    created = time.time()
    store.create("s1", SALAD, created)
    return LiveSession("s1", SALAD, created, store, **options)


def reopened(live: LiveSession, **options: Any) -> LiveSession:
    """The same session rebuilt from its store, as after a restart."""
    return LiveSession(live.id, live.spec, live.created, live.store, **options)


async def work_as_the_person(live: LiveSession, rounds: int) -> None:
    """The person starts their next task as soon as it may begin and finishes it at once,
    until the session ends or `rounds` checks have passed."""
    for _ in range(rounds):
        st = live.state()
        if st["finished"]:
            return
        h = st["human"]
        if h["current"]:
            await live.apply({"type": "task_done"})
        elif h["next"] and live.session.preds_done(h["next"]):
            await live.apply({"type": "task_started", "task": h["next"]})
        else:
            await asyncio.sleep(0.02)
