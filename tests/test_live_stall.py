"""A live session never hangs: stale plans, stalls and concurrent goal changes.

Regression for a console page test that hung on CI: after a goal change, the person's
next task waited for something nobody would ever do, and the page waited forever. The
parts it took apart: a plan solved for the old goal must not hand out tasks the new goal
dropped; a state in which nobody can start anything gets one re-plan, and if that does
not help the session stops with a reason; two goal changes planned at once (two console
sessions) must not share the planner's engine.
"""

import asyncio
import threading

import pytest

from heron.agents import default_team
from heron.api import decompose
from heron.decompose.planner import clear_caches
from heron.events import StepReplan, Utterance
from heron.problem import Schedule
from heron.server.live import LiveSession
from heron.server.store import EventStore
from heron.session import Session, SessionConfig
from heron.tasks import SubTask, TaskGraph
from tests.test_live_retiming import DEPS, DURATIONS, HandEstimator


def hand_session(fp1) -> Session:
    graph = TaskGraph(tasks=tuple(SubTask.parse(t) for t in DURATIONS), deps=DEPS)
    config = SessionConfig(time_limit=5.0, replan_on=("performance", "goal_change"))
    return Session(scene=fp1, team=default_team(), graph=graph, config=config, estimator=HandEstimator())


def only(schedule: Schedule, keep: set[str]) -> Schedule:
    return schedule.replace(entries=tuple(e for e in schedule.entries if e.task in keep))


def test_a_plan_for_the_old_goal_hands_out_no_dropped_task(fp1):
    graph = decompose("make salad", fp1)
    assert any("Apple" in t for t in graph.ids())
    s = Session(scene=fp1, team=default_team(), graph=graph, config=SessionConfig(time_limit=2.0))
    s.deferred = True  # as the console runs it: the re-plan is solved elsewhere, later
    s.apply(Utterance(t=1.0, text="make salad with tomato not apple"))
    assert s.pending == ["goal_change"]
    old_plan = {e.task for e in s.schedule.entries}
    assert any("Apple" in t for t in old_plan)  # the installed plan is still the old goal's
    for agent in ("human", "robot"):
        queue = s.remaining_for(agent)
        assert queue and all(t in s.graph.ids() for t in queue), (agent, queue)
        assert not any("Apple" in t for t in queue)


def test_a_stall_gets_a_re_plan_that_unsticks_it(fp1):
    s = hand_session(fp1)
    # A plan that lost three tasks: the robot's one task waits for two nobody will do.
    s.install("test", only(s.schedule, {"put_Tomato_in_Bowl"}))
    why = s.stalled()
    assert why == [
        "robot: put_Tomato_in_Bowl waits for pickup_Tomato, pickup_Bowl",
        "not planned for anyone: pickup_Tomato, pickup_Lettuce, pickup_Bowl",
    ]
    s.apply(StepReplan(t=0.0, reason="stalled"))
    assert s.stalled() == [] and s.stopped is None
    assert {e.task for e in s.schedule.entries} == set(DURATIONS)
    # the test's own install was at the same instant: one re-plan, its trigger combined
    assert s.replans[-1].trigger == "test+stalled" and len(s.replans) == 2


def test_a_stall_a_re_plan_cannot_fix_stops_the_session_with_the_reason(fp1):
    s = hand_session(fp1)
    # The robot tries the put before the tomato is fetched: the world refuses, the task is lost.
    assert s.why_not_ready("put_Tomato_in_Bowl") == "put_Tomato_in_Bowl waits for pickup_Tomato, pickup_Bowl"
    assert not s.start("put_Tomato_in_Bowl", "robot", 0.0)
    for agent, task, t in (("human", "pickup_Tomato", 10.0), ("robot", "pickup_Bowl", 15.0)):
        s.start(task, agent, t - DURATIONS[task][agent])
        s.finish(agent, t)
    s.start("pickup_Lettuce", "human", 10.0)
    assert s.stalled() == []  # the person is busy: not a stall
    s.finish("human", 14.0)
    assert s.stalled() == ["abandoned: put_Tomato_in_Bowl"]
    s.apply(StepReplan(t=14.0, reason="stalled"))
    assert s.stopped is not None and "abandoned: put_Tomato_in_Bowl" in s.stopped
    assert s.finished()


def test_the_console_re_plans_a_stalled_session_and_stores_why(tmp_path):
    async def run() -> tuple[list[dict], dict]:
        store = EventStore(tmp_path / "c.db")
        live = LiveSession("s1", {"goal": "make salad", "scene": "FloorPlan1"}, 0.0, store)
        store.create(live.id, live.spec, live.created)
        s = live.session
        roots = set(s.graph.ids()) - {b for _, b in s.graph.deps}
        s.install("test", only(s.schedule, set(s.graph.ids()) - roots))  # nobody does the first steps
        assert s.stalled()
        live.tick(s.now)
        assert not s.stalled() and s.stopped is None
        assert roots <= {e.task for e in s.schedule.entries}
        return store.events(live.id), live.state()

    events, state = asyncio.run(run())
    assert events[-1] == {"t": pytest.approx(events[-1]["t"]), "type": "step_replan", "reason": "stalled"}
    assert state["replans"][-1]["trigger"].split("+")[-1] == "stalled"  # (one re-plan an instant)


def test_goal_changes_planned_at_once_in_threads_all_succeed(fp1):
    clear_caches()
    goals = ["make salad", "make salad with tomato not apple", "make toast", "make coffee"] * 2
    errors: list[BaseException] = []
    graphs: dict[int, list[str]] = {}

    def plan(i: int, goal: str) -> None:
        try:
            graphs[i] = decompose(goal, fp1).ids()
        except BaseException as exc:  # the test reports any failure
            errors.append(exc)

    threads = [threading.Thread(target=plan, args=(i, g)) for i, g in enumerate(goals)]
    for th in threads:
        th.start()
    for th in threads:
        th.join(timeout=120)
    assert errors == []
    for i, goal in enumerate(goals):  # each as planned alone
        assert graphs[i] == decompose(goal, fp1).ids(), goal
