"""Re-plans: one per instant (count, trigger, trace, replay agree) and the trace names what caused each."""

import re

import pytest

from heron.api import simulate
from heron.events import Replanned
from heron.replay import check
from heron.session import Session
from heron.trace import format_trace
from tests.test_live_retiming import hand_session


@pytest.fixture
def run(fp1) -> Session:
    """A 1h1r plan with the hand-made durations (human: pickup_Tomato 10 s, pickup_Lettuce 4 s;
    robot: pickup_Bowl 5 s, put_Tomato_in_Bowl 8 s; no travel), driven by hand:

    - 0: the human starts pickup_Tomato (planned 0-10), the robot pickup_Bowl (0-5);
    - 5: the robot finishes on time: no re-plan;
    - 14: the human finishes pickup_Tomato, 4 s late (more than epsilon, 1 s): re-plan 1,
      caused by the person's end, not by a robot's;
    - 14: the robot starts put_Tomato_in_Bowl (planned 8 s: ends 22), the human pickup_Lettuce;
    - 24: the robot finishes 2 s late (10 s for 8): a re-plan; at the same instant the human
      pauses: a second re-plan at t = 24, the same re-plan (count 2, 'performance+pause').
    """
    s = hand_session(fp1)
    assert s.start("pickup_Tomato", "human", 0.0) and s.start("pickup_Bowl", "robot", 0.0)
    s.finish("robot", 5.0)
    assert len(s.replans) == 1
    s.finish("human", 14.0)
    assert s.start("put_Tomato_in_Bowl", "robot", 14.0) and s.start("pickup_Lettuce", "human", 14.0)
    s.finish("robot", 24.0)
    s.pause("human", 24.0, 3.0)
    return s


def test_a_late_person_is_traced_at_their_own_end(run):
    trace = format_trace(run, "hand")
    assert "[SimManager @ t=14.00s] Event: 'task_end (human)' on Task: 'pickup_Tomato'" in trace
    said = ">>> INTERRUPT: {} performance deviation detected: {} took {}s, planned {}s."
    assert said.format("Human", "pickup_Tomato", "14.00", "10.00") in trace
    assert "[SimManager @ t=24.00s] Event: 'task_end (robot)' on Task: 'put_Tomato_in_Bowl'" in trace
    assert said.format("Robot", "put_Tomato_in_Bowl", "10.00", "8.00") in trace
    assert "[SimManager @ t=24.00s] Event: 'human_interrupt_pause'" in trace
    assert "task_planned_end" not in trace  # no robot task was at its end when the person was late


def test_two_replans_at_one_instant_are_one(run):
    assert [(r.time, r.trigger, r.count) for r in run.replans] == [
        (0.0, "initial", 0),
        (14.0, "performance", 1),
        (24.0, "performance+pause", 2),
    ]
    assert run.results()["replanning_count"] == 2
    assert [c["trigger"] for c in run.results()["churn"]] == ["performance", "performance+pause"]
    records = [(e.t, e.trigger, e.count) for e in run.events if isinstance(e, Replanned)]
    assert records[-2:] == [(24.0, "performance", 2), (24.0, "performance+pause", 2)]  # the later stands
    counts = re.findall(r"Re-planning \(Count: (\d+)\)", format_trace(run, "hand"))
    assert counts == ["1", "2"]


def test_simulated_counts_agree_with_the_log_trace_and_replay(tmp_path):
    """Salad, seed 1: the robot ends pickup_Apple at 12.888 s, a re-plan, and the human's
    progress report at that same instant another: one re-plan. Every count agrees."""
    log = tmp_path / "run.jsonl"
    trial = simulate("make a salad", seed=1, mode="none", log=log)
    s = trial.session
    times = [r.time for r in s.replans[1:]]
    assert len(times) == len(set(times)), times
    assert 12.888 in times
    records = [e for e in s.events if isinstance(e, Replanned) and e.count > 0]
    assert trial.results()["replanning_count"] == len({e.t for e in records}) == max(e.count for e in records)
    trace = format_trace(s, "make a salad")
    assert len(re.findall(r"Re-planning \(Count: \d+\)", trace)) == trial.results()["replanning_count"]
    assert "[SimManager @ t=12.89s] Event: 'task_planned_end (robot)' on Task: 'pickup_Apple'" in trace
    assert check(log)[2] is None
