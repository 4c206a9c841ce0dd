"""The console keeps each instruction's decomposition (`heron.server.decompositions`) and
uses it only for exactly the same instruction, kitchen, current goal and decomposer; the
goal change worked out with it is the one worked out without it, at every state."""

from __future__ import annotations

import asyncio
import time

import pytest

pytest.importorskip("fastapi")

from heron.decompose import planner
from heron.decompose.recipes import RecipeDecomposer
from heron.events import Started, Utterance
from heron.server import decompositions
from heron.server.decompositions import Remembered, decomposition_key, known
from heron.server.live import LiveSession, new_session, work_out_change
from heron.server.store import EventStore
from heron.server.workers import Solvers
from heron.session import Session

SPEC = {"goal": "make a salad", "scene": "FloorPlan1"}
TEXT = "make salad with tomato not apple"


@pytest.fixture(autouse=True)
def _fresh():
    decompositions.forget()
    yield
    decompositions.forget()


def _at(step: int) -> Session:
    """A console session after `step` of the person's tasks were started (and all but the
    last one done): different states, the same kitchen and goal."""
    s = new_session(SPEC)
    s.deferred = True
    t = 1.0
    for i in range(step):
        task = s.remaining_for("human")[0]
        s.apply(Started(t=t, task=task, agent="human"))
        if i < step - 1:
            t += 30.0
            s.finish("human", t)
        t += 1.0
    return s


def _live(tmp_path, name: str, planners: Solvers | None) -> LiveSession:
    store = EventStore(tmp_path / f"{name}.db")
    store.create(name, SPEC, time.time())
    return LiveSession(name, SPEC, time.time(), store, speed=1.0, solvers=None, planners=planners)


def test_a_kept_decomposition_gives_the_change_worked_out_without_it_at_another_state(monkeypatch):
    first, later = _at(1), _at(2)
    _, made = work_out_change(first.without_history(), Utterance(t=2.0, text=TEXT))
    assert made is not None and made.goal is not None  # decomposed here: the server keeps it
    reference, made_again = work_out_change(later.without_history(), Utterance(t=40.0, text=TEXT))
    assert made_again is not None  # nothing was given, so it was decomposed again

    def not_again(*_args: object, **_kwargs: object) -> None:
        raise AssertionError("decomposed again although the kept decomposition was given")

    monkeypatch.setattr(RecipeDecomposer, "decompose", not_again)
    change, again = work_out_change(later.without_history(), Utterance(t=40.0, text=TEXT), made)
    assert again is None
    assert change == reference  # same graph, estimate and lost conditions
    assert change.graph is not None and not any(t.startswith("put_Apple") for t in change.graph.ids())


def test_a_decomposition_is_kept_only_for_its_exact_instruction_goal_and_kitchen(tmp_path):
    live = _live(tmp_path, "a", None)

    async def run() -> None:
        await live.apply({"type": "task_started", "task": live.session.remaining_for("human")[0]})
        key = decomposition_key(live.session, TEXT)
        await live.apply({"type": "utterance", "text": TEXT})
        assert known(key) is not None
        s = live.session  # its goal is now the changed one: another key
        assert decomposition_key(s, TEXT) != key and known(decomposition_key(s, TEXT)) is None
        assert known(decomposition_key(s, TEXT + " ")) is None
        other = s.scene.replace(name=s.scene.name + "-copy")
        assert decomposition_key(s, TEXT)[2] != decomposition_key(_with_scene(s, other), TEXT)[2]

    try:
        asyncio.run(run())
    finally:
        live.store.close()


def _with_scene(s: Session, scene) -> Session:
    view = s.without_history()
    view.scene = scene
    return view


def test_a_decomposer_that_may_answer_differently_is_never_remembered():
    s = _at(1)

    class Other:
        def decompose(self, utterance, scene, current=None):
            return RecipeDecomposer().decompose(utterance, scene, current)

    s.decomposer = Other()
    assert decomposition_key(s, TEXT) is None and known(None) is None


def test_remembered_answers_only_the_request_it_was_made_for():
    s = _at(1)
    kept = RecipeDecomposer().decompose("make a salad without lettuce", s.scene, s.graph.goal)
    wrapper = Remembered(RecipeDecomposer(), s.scene, TEXT, s.graph.goal, kept)
    assert wrapper.decompose(TEXT, s.scene, s.graph.goal) is kept
    asked = wrapper.decompose(TEXT, s.scene, None)  # another current goal: asked of the decomposer
    assert asked is not kept and wrapper.made is None
    fresh = Remembered(RecipeDecomposer(), s.scene, TEXT, s.graph.goal, None)
    made = fresh.decompose(TEXT, s.scene, s.graph.goal)
    assert fresh.made is made and not any(t.startswith("put_Apple") for t in made.ids())


def test_a_decomposition_made_in_a_planner_worker_is_kept_by_the_server(tmp_path):
    planner.clear_caches()
    pool = Solvers(1, niceness=0)  # at the tests' priority, as in test_console_workers (UNNICED)
    live = _live(tmp_path, "w", pool)

    async def run() -> None:
        await live.apply({"type": "task_started", "task": live.session.remaining_for("human")[0]})
        key = decomposition_key(live.session, TEXT)
        assert known(key) is None
        await live.apply({"type": "utterance", "text": TEXT})
        kept = known(key)
        assert kept is not None and kept.goal is not None and kept.goal.utterance == TEXT

    try:
        asyncio.run(run())
    finally:
        pool.close()
        live.store.close()
