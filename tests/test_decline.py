"""Declined tasks: re-planned to another capable agent and never given back; a task nobody
else can do ends in a plain question and, answered, in a changed goal; replays exactly."""

from __future__ import annotations

import json

import networkx as nx
import pytest

from heron import api
from heron.errors import SessionError
from heron.events import Declined, Replanned
from heron.human import HumanParams
from heron.session import Session, SessionConfig
from heron.simulate import simulate


@pytest.fixture(scope="module")
def salad():
    scene = api.benchmark_scene("salad")
    return scene, api.decompose("make a salad", scene)


def session(salad) -> Session:
    scene, graph = salad
    from heron.agents import default_team

    return Session(scene=scene, team=default_team(), graph=graph, config=SessionConfig(time_limit=1.0))


def on(s: Session, agent: str) -> set[str]:
    return {e.task for e in s.schedule.entries if e.agent == agent}


def do_before(s: Session, task: str) -> None:
    """Everything `task` waits for, done one at a time by its planned agent."""
    before = nx.ancestors(s.graph.digraph(), task)
    for t in [t for t in s.graph.ids() if t in before]:
        agent = s.schedule.entry(t).agent
        assert s.start(t, agent, s.now), s.failures
        s.finish(agent, s.now + 5.0)


def test_declined_task_goes_to_the_robot_and_never_comes_back(salad):
    scene, graph = salad
    params = HumanParams(p_decline={"pickup": 1.0})  # the person declines every pickup offered
    trial = simulate(graph, scene, seed=3, mode="decline", human=params)
    s = trial.session
    declined = {t for a, t in s.results()["declined"] if a == "human"}
    assert declined and all(t.startswith("pickup_") for t in declined)
    gone: set[str] = set()
    for event in s.events:  # no plan made after a decline (in event order) gives the task back
        if isinstance(event, Declined):
            gone.add(event.task)
        elif isinstance(event, Replanned):  # (a second record at one instant: the plan that stands)
            rp = s.replans[event.count]
            assert not ({e.task for e in rp.schedule.entries if e.agent == "human"} & gone)
    for task in declined:
        assert s.done[task].agent == "robot"
    assert s.results()["success"], s.results()["failures"]


def test_decline_re_plans_immediately_to_the_other_capable_agent(salad):
    s = session(salad)
    task = next(t for t in sorted(on(s, "human")) if "robot" in s.problem.task(t).duration)
    s.decline("human", task, 0.0)
    assert s.replans[-1].trigger == "decline"
    assert s.schedule.entry(task).agent == "robot"
    assert task not in s.remaining_for("human")
    assert not s.questions


def test_declining_a_human_only_task_asks_a_plain_question_and_holds_it(salad):
    s = session(salad)
    s.decline("human", "slice_Tomato", 0.0)
    q = s.questions["slice_Tomato"]
    # slice_Tomato needs a knife (robots may not) and put_Tomato_in_Bowl waits on it
    assert q.tasks == ("slice_Tomato", "put_Tomato_in_Bowl")
    assert q.conditions == ("Tomato sliced", "Tomato in Bowl")
    assert "nobody else can do it" in q.text and "knife" in q.text
    # the answers the console's buttons give ("Drop that part", "I will do it after all")
    assert q.text.startswith("The person declined slice_Tomato")
    dropped = "slice_Tomato and what waits on it (put_Tomato_in_Bowl) and what only served it (pickup_Tomato)"
    assert f"Drop that part of the goal ({dropped})" in q.text
    assert "Drop that part of the goal" in q.text and q.text.endswith("will the person do it after all?")
    planned = {e.task for e in s.schedule.entries}
    assert s.schedule.has_solution and not planned & set(q.tasks)
    assert "slice_Lettuce" in planned  # the rest of the goal is still planned
    assert not s.finished()
    res = s.results()
    assert not res["success"] and res["questions"] == [q.text]


def test_answer_drop_changes_the_goal(salad):
    s = session(salad)
    s.decline("human", "slice_Tomato", 0.0)
    s.answer("slice_Tomato", drop=True, t=1.0)
    assert not s.questions
    conds = {str(c) for c in s.graph.goal.conditions}
    assert conds == {"Lettuce sliced", "Lettuce in Bowl", "Apple sliced", "Apple in Bowl"}
    assert "Tomato" not in s.graph.goal.items
    assert "slice_Tomato" not in s.graph.ids() and "put_Tomato_in_Bowl" not in s.graph.ids()
    # fetching the tomato only served the dropped part: it goes too (it stayed in the plan)
    assert "pickup_Tomato" not in s.graph.ids()
    assert s.graph.ids() == [
        "open_Drawer", "pickup_Knife", "pickup_Bowl", "pickup_Lettuce", "slice_Lettuce",
        "put_Lettuce_in_Bowl", "pickup_Apple", "slice_Apple", "put_Apple_in_Bowl",
    ]  # fmt: skip
    assert s.results()["dropped_conditions"] == ["Tomato sliced", "Tomato in Bowl"]
    assert {e.task for e in s.schedule.entries}.isdisjoint({"slice_Tomato", "put_Tomato_in_Bowl"})


def test_answer_keep_gives_the_task_back(salad):
    s = session(salad)
    s.decline("human", "slice_Tomato", 0.0)
    s.answer("slice_Tomato", drop=False, t=1.0)
    assert not s.questions and "slice_Tomato" not in s.declined["human"]
    assert s.schedule.entry("slice_Tomato").agent == "human"


def test_doing_a_declined_task_takes_it_back_as_keep_would(salad):
    s = session(salad)
    s.decline("human", "slice_Tomato", 0.0)
    assert "put_Tomato_in_Bowl" not in {e.task for e in s.schedule.entries}  # held by the question
    do_before(s, "slice_Tomato")
    assert s.start("slice_Tomato", "human", s.now)  # not answered: the person just does it
    assert not s.questions and "slice_Tomato" not in s.declined["human"]
    assert s.replans[-1].trigger == "decline" and s.results()["declined"] == []
    assert "put_Tomato_in_Bowl" in {e.task for e in s.schedule.entries}  # back in the plan
    s.finish("human", s.now + 5.0)
    assert "put_Tomato_in_Bowl" in s.remaining_for("human") + s.remaining_for("robot")
    assert s.results()["questions"] == []


def test_a_robot_doing_a_task_the_person_declined_keeps_the_decline(salad):
    s = session(salad)
    task = next(t for t in sorted(on(s, "human")) if "robot" in s.problem.task(t).duration)
    s.decline("human", task, 0.0)
    assert not s.questions
    do_before(s, task)
    assert s.start(task, "robot", s.now)
    assert task in s.declined["human"]  # the robot took it as planned: the person's decline stands


def test_bad_declines_are_refused_with_the_reason(salad):
    s = session(salad)
    with pytest.raises(SessionError, match="only a person"):
        s.decline("robot", "pickup_Bowl", 0.0)
    with pytest.raises(SessionError, match="not in the plan"):
        s.decline("human", "slice_Banana", 0.0)
    s.decline("human", "pickup_Bowl", 0.0)
    with pytest.raises(SessionError, match="already declined"):
        s.decline("human", "pickup_Bowl", 0.0)
    with pytest.raises(SessionError, match="no open question"):
        s.answer("pickup_Bowl", drop=True, t=0.0)


def test_simulated_declines_are_seeded_and_replay_exactly(tmp_path):
    logs = []
    for name in ("a", "b"):
        path = tmp_path / f"{name}.jsonl"
        api.simulate("make a salad", seed=7, mode="decline", time_limit=5.0, log=path)
        events = [json.loads(line) for line in path.read_text().splitlines()]
        logs.append([{k: v for k, v in e.items() if k != "solve_seconds"} for e in events])
    assert logs[0] == logs[1]  # the same events at the same times (solver wall time aside)
    kinds = {e["type"] for e in logs[0]}
    assert {"task_declined", "question", "question_answered"} <= kinds
    session, _, logged = api.replay(tmp_path / "a.jsonl")
    assert {"type": "final", **session.results()} == logged
    assert logged["dropped_conditions"] and not logged["success"]  # a part of the dish was dropped


def test_console_api_decline_question_and_answer(tmp_path):
    pytest.importorskip("fastapi")
    import httpx

    from tests.test_console import Server, drive

    server = Server(tmp_path / "console.db", speed=20.0).start()
    try:
        with httpx.Client(base_url=server.url, timeout=30) as c:
            st = c.post("/api/sessions", json={"goal": "make a salad"}).json()
            sid = st["id"]
            post = lambda body: c.post(f"/api/sessions/{sid}/events", json=body)  # noqa: E731
            assert post({"type": "decline"}).status_code == 422  # which task?
            r = post({"type": "decline", "task": "slice_Tomato"})
            assert r.status_code == 200, r.text
            st = r.json()
            assert st["human"]["declined"] == ["slice_Tomato"]
            [q] = st["questions"]
            assert q["task"] == "slice_Tomato" and "nobody else can do it" in q["text"]
            assert post({"type": "decline", "task": "slice_Tomato"}).status_code == 409
            assert post({"type": "answer", "task": "slice_Tomato"}).status_code == 422  # drop?
            st = post({"type": "answer", "task": "slice_Tomato", "drop": True}).json()
            assert not st["questions"] and "slice_Tomato" not in st["tasks"]
            st = drive(c, sid, pause=False)
        res = st["results"]  # what is left of the goal is met; the dish as asked was not made
        assert st["finished"] and res["goal_met"] and not res["success"]
        assert res["dropped_conditions"] == ["Tomato sliced", "Tomato in Bowl"]
        assert st["results"]["dropped_conditions"] == ["Tomato sliced", "Tomato in Bowl"]
    finally:
        server.stop()


def test_a_drop_answer_removes_what_only_served_the_dropped_part_in_the_console(tmp_path):
    """The console's session (the one Session logic): declined, answered 'drop', the settled
    plan has no pickup_Tomato and the what-changed words say it was removed."""
    import asyncio

    from heron.server.workers import Solvers
    from tests.live_console import salad_console

    pool = Solvers(1, niceness=0)  # re-plans solved as the server does: their words are said

    async def run():
        live = salad_console(tmp_path, speed=1.0, solvers=pool)
        await live.apply({"type": "task_declined", "task": "slice_Tomato"}, wait=True)
        await live.apply({"type": "question_answered", "task": "slice_Tomato", "drop": True}, wait=True)
        return live

    live = asyncio.run(run())
    try:
        st = live.state()
        assert not {"pickup_Tomato", "slice_Tomato", "put_Tomato_in_Bowl"} & set(st["tasks"])
        assert "pickup_Tomato" not in {e.task for e in live.session.schedule.entries}
        lines = [line for c in live.changes for line in c["lines"]]
        assert "pickup_Tomato removed" in lines
    finally:
        pool.close()
        live.store.close()


def test_a_running_task_that_only_served_the_dropped_part_is_called_off(salad):
    """The robot is fetching the tomato when the person drops its slicing: it is called off
    (as for "salad without tomato"), not left to fetch a tomato no one will use."""
    s = session(salad)
    do_before(s, "pickup_Tomato")
    agent = "robot"
    assert s.start("pickup_Tomato", agent, s.now), s.failures
    s.decline("human", "slice_Tomato", s.now)
    s.answer("slice_Tomato", drop=True, t=s.now)
    assert [(e.agent, e.task) for e in s.called_off] == [(agent, "pickup_Tomato")]
    assert "pickup_Tomato" not in {e.task for e in s.schedule.entries}
