"""The console's heavy work done in worker processes, and what crosses back.

A new session is built in a solver worker (`make_session`) and a goal change is worked out
in the planner worker (`work_out_change`, on the session without its history); the server
only installs the result. These tests run the real worker processes and check that what
comes back is the session (or change) the server would have made itself, field by field;
that an expectation is only used for the event and state it was worked out for; that a
refusal or a dying worker changes and stores nothing; and that a kitchen sent twice is
rebuilt once on the other side.
"""

from __future__ import annotations

import asyncio
import dataclasses
import os
import pickle
import time

import pytest

pytest.importorskip("fastapi")

import heron.server.live as live_module
from heron import session as session_module
from heron.decompose import planner
from heron.events import Pause, Started, Utterance
from heron.server.live import LiveSession, Rejected, make_session, new_session, work_out_change
from heron.server.store import EventStore
from heron.server.workers import Solvers
from heron.session import GoalChange, Session

SPEC = {"goal": "make a salad", "scene": "FloorPlan1"}
#: The tests' worker runs at the tests' own priority: at the server's +15 a worker starved
#: by the other test processes (CI runs them on every core) could see its solve cut by
#: the wall-clock guard and return another schedule, which is not what is tested here.
UNNICED = 0
TEXT = "make salad with tomato not apple"


def _fields(s: Session) -> dict:
    """Every field of a Session, without the solver's wall time (the only thing that differs
    between two solves of the same problem)."""
    out = {f.name: getattr(s, f.name) for f in dataclasses.fields(s)}
    out["schedule"] = s.schedule.replace(solve_seconds=0.0)
    out["replans"] = [
        dataclasses.replace(r, schedule=r.schedule.replace(solve_seconds=0.0)) for r in s.replans
    ]
    out["events"] = [{k: v for k, v in e.to_dict().items() if k != "solve_seconds"} for e in s.events]
    return out


def _assert_same(a: Session, b: Session) -> None:
    fa, fb = _fields(a), _fields(b)
    differ = [name for name in fa if fa[name] != fb[name]]
    assert differ == [], f"fields that differ: {differ}"


def _started() -> Session:
    s = new_session(SPEC)
    s.deferred = True  # as the console runs it: re-plans are solved by the workers
    s.apply(Started(t=1.0, task=s.remaining_for("human")[0], agent="human"))
    return s


def _die(*_args: object) -> None:
    """A worker that dies (as one killed or out of memory does)."""
    os._exit(3)


_KEPT: list[object] = []


def _identity(scene: object) -> tuple[int, object]:
    """(In the worker.) Which object arrived; kept alive, so a rebuilt one gets another id."""
    _KEPT.append(scene)
    return id(scene), scene


def _forget_caches() -> None:
    """So the worker (forked from this process) cannot just hand back answers cached here."""
    planner.clear_caches()
    session_module._SOLVED.clear()  # noqa: SLF001


def test_a_session_built_in_a_worker_equals_one_built_here():
    _forget_caches()
    pool = Solvers(1, niceness=UNNICED)
    try:
        made = asyncio.run(make_session(SPEC, pool))
    finally:
        pool.close()
    here = new_session(SPEC)
    _assert_same(made, here)
    assert made.schedule.has_solution and made.replans[0].trigger == "initial"


def test_a_goal_change_worked_out_in_a_worker_applies_as_here(monkeypatch):
    here, there = _started(), _started()
    here.apply(Utterance(t=2.0, text=TEXT))  # worked out in this process: the reference
    _forget_caches()
    pool = Solvers(1, niceness=UNNICED)
    try:
        sent = there.without_history()
        change, _ = asyncio.run(pool.run(work_out_change, sent, Utterance(t=2.0, text=TEXT)))
    finally:
        pool.close()
    assert isinstance(change, GoalChange) and change.graph is not None and change.estimate is not None
    there.expect(Utterance(t=2.0, text=TEXT), change)

    def not_here(*_args: object) -> None:
        raise AssertionError("worked out again in the server although the worker's change was given")

    monkeypatch.setattr(Session, "work_out", not_here)
    there.apply(Utterance(t=2.0, text=TEXT))
    _assert_same(there, here)
    assert not any(t.startswith("put_Apple") for t in there.graph.ids())
    assert there.pending == ["goal_change"] and there.expected is None


def test_an_expectation_serves_only_its_own_event_at_its_own_state():
    s = _started()
    other = s.work_out(Utterance(t=2.0, text=TEXT))
    assert other.graph is not None and other.graph != s.graph
    before = s.graph
    s.expect(Utterance(t=2.0, text=TEXT), other)
    s.apply(Utterance(t=2.0, text="make a salad"))  # another instruction: the goal it has already
    assert s.graph == before and s.expected is None

    s = _started()
    s.expect(Utterance(t=2.0, text=TEXT), GoalChange())  # "nothing changes", for this state only
    s.apply(Pause(t=3.0, agent="human", duration=5.0))  # the state moves on
    assert s.expected is None
    s.apply(Utterance(t=4.0, text=TEXT))  # so this is worked out anew
    assert not any(t.startswith("put_Apple") for t in s.graph.ids())
    assert s.pending == ["pause", "goal_change"]


def test_an_instruction_that_cannot_be_done_is_refused_with_its_reason():
    s = _started()
    sent = pickle.loads(pickle.dumps(s.without_history()))  # as a worker gets it
    why, made = work_out_change(sent, Utterance(t=2.0, text="make sushi"))
    assert isinstance(why, str) and "sushi" in why and made is None


def _live(tmp_path, planners: Solvers | None) -> LiveSession:
    store = EventStore(tmp_path / "c.db")
    store.create("s", SPEC, time.time())
    return LiveSession("s", SPEC, time.time(), store, speed=1.0, solvers=None, planners=planners)


def test_a_refused_instruction_changes_and_stores_nothing(tmp_path):
    pool = Solvers(1, niceness=UNNICED)
    live = _live(tmp_path, pool)

    async def run() -> None:
        await live.apply({"type": "task_started", "task": live.session.remaining_for("human")[0]})
        stored, events = live.store.count("s"), len(live.session.events)
        with pytest.raises(Rejected) as refused:
            await live.apply({"type": "utterance", "text": "make sushi"})
        assert refused.value.status == 422 and "sushi" in str(refused.value)
        live.store.flush()
        assert (live.store.count("s"), len(live.session.events)) == (stored, events)

    try:
        asyncio.run(run())
    finally:
        pool.close()
        live.store.close()


def test_a_dying_worker_is_a_503_that_stores_nothing_and_the_next_try_works(tmp_path, monkeypatch):
    pool = Solvers(1, niceness=UNNICED)
    live = _live(tmp_path, pool)

    async def run() -> None:
        await live.apply({"type": "task_started", "task": live.session.remaining_for("human")[0]})
        stored, events, graph = live.store.count("s"), len(live.session.events), live.session.graph
        monkeypatch.setattr(live_module, "work_out_change", _die)  # the workers fork with it
        with pytest.raises(Rejected) as died:
            await live.apply({"type": "utterance", "text": TEXT})
        assert died.value.status == 503 and "died twice" in str(died.value)
        assert "nothing was stored" in str(died.value)
        live.store.flush()
        now = (live.store.count("s"), len(live.session.events), live.session.graph)
        assert now == (stored, events, graph), "a refused instruction changed or stored something"
        monkeypatch.undo()
        await live.apply({"type": "utterance", "text": TEXT})  # fresh workers: it goes through
        assert live.store.count("s") == stored + 1
        assert not any(t.startswith("put_Apple") for t in live.session.graph.ids())

    try:
        asyncio.run(run())
    finally:
        pool.close()
        live.store.close()


def test_a_new_session_whose_worker_dies_is_a_503(monkeypatch):
    monkeypatch.setattr(live_module, "build_session", _die)
    pool = Solvers(1, niceness=UNNICED)
    try:
        with pytest.raises(Rejected) as died:
            asyncio.run(make_session(SPEC, pool))
    finally:
        pool.close()
    assert died.value.status == 503 and "nothing was stored" in str(died.value)


def test_a_kitchen_sent_twice_is_rebuilt_once_in_the_worker_and_comes_back_as_itself():
    scene = new_session(SPEC).scene
    moved = scene.replace(name=scene.name + "-copy")
    pool = Solvers(1, niceness=UNNICED)

    async def run() -> list[tuple[int, object]]:
        return [await pool.run(_identity, s) for s in (scene, scene, moved)]

    try:
        (first, back), (second, _), (third, moved_back) = asyncio.run(run())
    finally:
        pool.close()
    assert first == second, "the same kitchen was rebuilt for the second call"
    assert third != first and moved_back == moved
    assert back is scene  # this process knew its bytes: no copy is made


def _estimator_in_worker(estimator) -> tuple[bool, bool, dict, str | None]:
    """(Its tables are the worker's own parsed bundled ones, an estimate is remembered,
    its tables, its work area.)"""
    from heron.data_tables import data_table

    made = new_session(SPEC)
    first = estimator.estimate(made.graph, made.scene, made.team)
    again = estimator.estimate(made.graph, made.scene, made.team)
    bundled = estimator.tables is data_table("physics.yaml")
    return bundled, first is again, estimator.tables, estimator.work_area


def test_a_physics_estimator_reaches_a_worker_with_its_tables_and_remembers_there():
    """With the bundled tables it arrives holding the worker's own parsed ones (so its
    estimates are remembered there); with tables of its own it keeps them."""
    from heron.data_tables import data_table
    from heron.estimate.physics import PhysicsEstimator

    tables = {**data_table("physics.yaml"), "note": "a copy of its own"}
    counter = new_session(SPEC).scene.of_type("CounterTop")[0].id
    pool = Solvers(1, niceness=UNNICED)

    async def run() -> list[tuple[bool, bool, dict, str | None]]:
        estimators = (PhysicsEstimator(work_area=counter), PhysicsEstimator(tables=tables))
        return [await pool.run(_estimator_in_worker, e) for e in estimators]

    try:
        (shared, remembered, _, area), (own, own_remembered, kept, _) = asyncio.run(run())
    finally:
        pool.close()
    assert shared and remembered and area == counter
    assert not own and not own_remembered and kept == tables
