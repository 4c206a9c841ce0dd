"""Turns at the console's solver workers: new sessions do not hold up running sessions' re-plans.

`Turns` hands out one turn per worker; a new session holds at most half of them (at least
one) and gets a turn that frees up first, a re-plan any other, each kind in order of
asking. Before, fifty sessions created at once sat in the pool's queue and every re-plan
of the first ones waited behind all of them. A live session also reports where its last
re-plan's time went (`solve_timing`), which bench_console tabulates.
"""

from __future__ import annotations

import asyncio
import time

import pytest

pytest.importorskip("fastapi")

from heron.server.live import LiveSession
from heron.server.store import EventStore
from heron.server.workers import Solvers, Turns

SPEC = {"goal": "make a salad", "scene": "FloorPlan1"}


async def _hold(turns: Turns, kind: str, name: str, order: list[str], release: asyncio.Event) -> None:
    async with turns(kind):
        order.append(name)
        await release.wait()


def test_new_sessions_hold_at_most_half_the_turns_and_replans_get_the_rest():
    async def run() -> list[str]:
        turns, order, release = Turns(2), [], asyncio.Event()
        tasks = [asyncio.create_task(_hold(turns, "session", f"s{i}", order, release)) for i in range(3)]
        await asyncio.sleep(0)
        tasks.append(asyncio.create_task(_hold(turns, "solve", "r0", order, release)))
        await asyncio.sleep(0.01)
        started = list(order)  # one session and the re-plan, though two more sessions asked first
        release.set()
        await asyncio.gather(*tasks)
        return started + order[len(started) :]

    order = asyncio.run(run())
    assert order[:2] == ["s0", "r0"]
    assert order[2:] == ["s1", "s2"]  # then the sessions, in order of asking


def test_a_freed_turn_goes_to_a_waiting_session_first_and_replans_keep_their_order():
    async def run() -> list[str]:
        turns, order = Turns(2), []
        first, second = asyncio.Event(), asyncio.Event()
        hold = [asyncio.create_task(_hold(turns, "solve", f"r{i}", order, first)) for i in range(2)]
        await asyncio.sleep(0)
        rest = [asyncio.create_task(_hold(turns, "solve", f"r{i}", order, second)) for i in (2, 3)]
        await asyncio.sleep(0)
        rest.append(asyncio.create_task(_hold(turns, "session", "s0", order, second)))
        await asyncio.sleep(0.01)
        first.set()  # both turns free up: the session takes one, the oldest re-plan the other
        await asyncio.sleep(0.01)
        taken = list(order)
        second.set()
        await asyncio.gather(*hold, *rest)
        return taken

    assert asyncio.run(run()) == ["r0", "r1", "s0", "r2"]


def test_a_waiter_cancelled_after_it_was_handed_a_turn_passes_it_on():
    async def run() -> tuple[int, list[str]]:
        turns, order, release = Turns(1), [], asyncio.Event()
        mine = turns("solve")
        await mine.__aenter__()
        waiter = asyncio.create_task(_hold(turns, "solve", "b", order, release))
        late = asyncio.create_task(_hold(turns, "solve", "c", order, release))
        await asyncio.sleep(0)  # both wait
        await mine.__aexit__(None, None, None)  # the turn is handed to b, which has not run yet
        waiter.cancel()
        release.set()
        await asyncio.gather(waiter, late, return_exceptions=True)
        return turns.held.total(), order

    held, order = asyncio.run(run())
    assert order == ["c"] and held == 0


def test_a_solved_replan_reports_where_its_time_went(tmp_path):
    store = EventStore(tmp_path / "c.db")
    store.create("s", SPEC, time.time())
    pool = Solvers(1, niceness=0)
    live = LiveSession("s", SPEC, time.time(), store, speed=1.0, solvers=pool)

    async def run() -> dict:
        await live.apply({"type": "task_started", "task": live.session.remaining_for("human")[0]})
        assert live.state()["solve_timing"] is None  # nothing solved live yet
        await live.apply({"type": "pause", "duration": 6.0}, wait=True)
        return live.state()

    try:
        state = asyncio.run(run())
    finally:
        pool.close()
        store.close()
    timing = state["solve_timing"]
    assert state["replans"][-1]["trigger"] == "pause" and not state["replanning"]
    assert set(timing) == {"queued", "build", "transfer", "worker", "worker_cpu", "install", "superseded"}
    assert timing["worker_cpu"] > 0 and timing["worker"] > 0 and timing["superseded"] is False
    assert all(timing[k] >= 0 for k in ("queued", "build", "transfer", "install"))
