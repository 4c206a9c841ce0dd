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


def _claim_as(store: SharedPlans, key: str, pid: int) -> None:
    """Mark `key` as being solved by process `pid` (as another worker would)."""
    store._conn().execute("INSERT INTO claims VALUES (?, ?)", (key, pid))  # noqa: SLF001


def test_a_problem_another_live_process_is_solving_is_waited_for(tmp_path):
    """The parent process (alive) holds the claim and puts the plan a moment later: the
    claim here answers with that plan (no solve here), and the claim is gone."""
    import threading

    path = str(tmp_path / "p.db")
    store, other = SharedPlans(path), SharedPlans(path)
    graph = _plan()
    _claim_as(store, "k", os.getppid())
    threading.Timer(0.2, other.put, ("k", graph)).start()
    assert store.claim("k") == graph
    assert store._conn().execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0  # noqa: SLF001


def test_a_claim_of_a_process_that_is_gone_is_taken_over(tmp_path):
    import subprocess
    import sys

    store = SharedPlans(str(tmp_path / "p.db"))
    said = [sys.executable, "-c", "import os; print(os.getpid())"]
    gone = subprocess.run(said, capture_output=True, text=True, check=True)
    _claim_as(store, "k", int(gone.stdout))
    assert store.claim("k") is None  # solve it here
    row = store._conn().execute("SELECT pid FROM claims WHERE key = 'k'").fetchone()  # noqa: SLF001
    assert row == (os.getpid(),)


def test_a_claim_is_let_go_when_the_planner_fails(shared, monkeypatch):
    """A solve that raises leaves no claim behind (a waiter then solves it itself)."""

    def broken(*_args: object) -> None:
        raise RuntimeError("planner broke")

    monkeypatch.setattr(planner, "_run_planner", broken)
    with pytest.raises(RuntimeError, match="planner broke"):
        _plan()
    assert shared._conn().execute("SELECT COUNT(*) FROM claims").fetchone()[0] == 0  # noqa: SLF001


def test_the_planner_waits_for_a_problem_claimed_elsewhere_instead_of_solving_it(shared, monkeypatch):
    import threading

    here = _plan()
    (key,) = shared._conn().execute("SELECT key FROM plans").fetchone()  # noqa: SLF001
    shared._conn().execute("DELETE FROM plans")  # noqa: SLF001  (as if not solved yet)
    _forget_here()
    _claim_as(shared, key, os.getppid())
    threading.Timer(0.2, SharedPlans(shared.path).put, (key, here)).start()
    monkeypatch.setattr(planner, "_run_planner", _no_planner)
    assert _plan() == here
