"""Solved planning problems shared between processes (`heron.decompose.shared_plans`): a
plan another process solved is used for exactly its problem, without running the planner;
a broken store is only a miss; `clear_caches` forgets shared plans too."""

from __future__ import annotations

import multiprocessing
import os

import pytest

from heron.decompose import planner
from heron.decompose.recipes import parse_goal
from heron.decompose.shared_plans import SharedPlans
from heron.scene import load_scene

SALAD = "make a salad"


@pytest.fixture
def shared(tmp_path):
    planner.clear_caches()
    planner.share_plans(str(tmp_path / "plans.db"))
    yield planner._SHARED  # noqa: SLF001
    planner.share_plans(None)
    planner.clear_caches()


def _forget_here() -> None:
    """This process's own caches only (as in another process that has not planned yet)."""
    planner._CACHE.clear()  # noqa: SLF001
    planner._PROBLEMS.clear()  # noqa: SLF001


def _no_planner(*_args: object) -> None:
    raise AssertionError("the planner ran although the problem was solved by another process")


def _plan(text: str = SALAD):
    scene = load_scene("FloorPlan1")
    return planner.plan_goal(parse_goal(text), scene)


@pytest.mark.usefixtures("shared")
def test_a_plan_solved_by_another_process_is_used_without_planning(monkeypatch):
    here = _plan()
    _forget_here()
    monkeypatch.setattr(planner, "_run_planner", _no_planner)
    assert _plan() == here
    with pytest.raises(AssertionError, match="the planner ran"):
        _plan("make a salad without lettuce")  # another problem: never served from the store


def _plan_in_child(out) -> None:
    planner._CACHE.clear()  # noqa: SLF001
    planner._PROBLEMS.clear()  # noqa: SLF001
    planner._run_planner = _no_planner  # noqa: SLF001
    try:
        out.put(_plan().model_dump_json())
    except Exception as exc:  # said, so the test fails with it instead of waiting
        out.put(f"{type(exc).__name__}: {exc}")


@pytest.mark.usefixtures("shared")
def test_a_forked_process_reads_what_this_one_solved():
    here = _plan()
    ctx = multiprocessing.get_context("fork")
    out = ctx.Queue()
    child = ctx.Process(target=_plan_in_child, args=(out,))
    child.start()
    there = out.get(timeout=120)
    child.join(timeout=60)
    assert child.exitcode == 0 and there == here.model_dump_json()


@pytest.mark.usefixtures("shared")
def test_clear_caches_forgets_shared_plans_too(monkeypatch):
    _plan()
    planner.clear_caches()
    monkeypatch.setattr(planner, "_run_planner", _no_planner)
    with pytest.raises(AssertionError, match="the planner ran"):
        _plan()


def test_a_store_that_cannot_be_used_is_a_miss_and_the_planner_runs(tmp_path):
    planner.clear_caches()
    planner.share_plans(str(tmp_path / "missing" / "dir" / "plans.db"))
    try:
        graph = _plan()
        assert graph.tasks and planner._SHARED.get("anything") is None  # noqa: SLF001
    finally:
        planner.share_plans(None)
        planner.clear_caches()


def test_a_store_reconnects_in_a_new_process(tmp_path):
    store = SharedPlans(str(tmp_path / "p.db"))
    graph = _plan()
    store.put("k", graph)
    store._pid = os.getpid() + 1  # noqa: SLF001  (as after a fork: the old connection is not reused)
    assert store.get("k") == graph and store._pid == os.getpid()  # noqa: SLF001
