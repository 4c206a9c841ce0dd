"""A goal change's task planning done in a worker process and handed to the server.

`plan_goal_change` runs in the console's planner worker; the server `remember`s what it
returns, so checking and applying the instruction are look-ups. The test runs the function
in this process, forgets every plan, and then forbids planning: the session must apply
the goal change from the handed-over plans alone, and get the same graph as planning here.
"""

import pickle

import pytest

from heron.agents import default_team
from heron.api import decompose
from heron.decompose import planner
from heron.errors import HeronError
from heron.events import Utterance
from heron.server.live import LIVE_CONFIG, plan_goal_change
from heron.session import Session

TEXT = "make salad with tomato not apple"


def started_session(fp1) -> Session:
    s = Session(scene=fp1, team=default_team(), graph=decompose("make a salad", fp1), config=LIVE_CONFIG)
    s.start(s.remaining_for("human")[0], "human", 1.0)
    return s


def test_a_goal_change_applies_from_plans_made_in_a_worker(fp1, monkeypatch):
    here = started_session(fp1)
    here.apply(Utterance(t=2.0, text=TEXT))  # planned in this process: the reference
    s = started_session(fp1)
    args = (s.decomposer, s.scene, TEXT, s.graph.goal, s.world_after_running())
    sent = pickle.loads(pickle.dumps(args))  # to and from a process, as the server's worker does
    plans = pickle.loads(pickle.dumps(plan_goal_change(*sent)))
    assert plans, "the worker handed over no plans"
    planner.clear_caches()
    planner.remember(plans)

    def no_planning(*_):
        raise AssertionError("planned again in the server although the worker's plans were given")

    monkeypatch.setattr(planner, "_solve", no_planning)
    s.apply(Utterance(t=2.0, text=TEXT))
    assert s.graph.ids() == here.graph.ids() and s.graph.deps == here.graph.deps
    assert not any(t.startswith("put_Apple") for t in s.graph.ids())


def test_an_instruction_that_cannot_be_planned_hands_over_nothing(fp1):
    s = started_session(fp1)
    args = (s.decomposer, s.scene, "make sushi", s.graph.goal, s.world_after_running())
    assert plan_goal_change(*args) == {}
    with pytest.raises(HeronError, match="sushi"):  # the server's own check then says why
        s.decomposer.decompose("make sushi", s.scene, current=s.graph.goal)
