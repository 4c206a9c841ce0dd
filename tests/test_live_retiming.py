"""Live re-timing on the Session: the plan never lies before now while someone is late."""

import pytest

from heron.agents import default_team
from heron.estimate import Estimate
from heron.events import Done, Progress, Started
from heron.problem import Problem, ProblemAgent, ProblemTask
from heron.session import Session, SessionConfig
from heron.tasks import SubTask, TaskGraph

#: Hand-made durations. The optimum (by hand): the human picks the tomato (0-10) and then
#: the lettuce (10-14); the robot picks the bowl (0-5) and puts the tomato in it (10-18).
DURATIONS = {
    "pickup_Tomato": {"human": 10.0},
    "pickup_Lettuce": {"human": 4.0},
    "pickup_Bowl": {"robot": 5.0},
    "put_Tomato_in_Bowl": {"robot": 8.0},
}
DEPS = (("pickup_Tomato", "put_Tomato_in_Bowl"), ("pickup_Bowl", "put_Tomato_in_Bowl"))


class HandEstimator:
    """An estimator that returns the hand-made durations above (no travel)."""

    def estimate(self, graph, scene, team) -> Estimate:  # noqa: ARG002 - the Protocol's signature
        problem = Problem(
            agents=tuple(ProblemAgent(id=a.id, kind=a.kind) for a in team.agents),
            tasks=tuple(ProblemTask(id=t, duration=DURATIONS[t]) for t in graph.ids()),
            deps=tuple(graph.deps),
        )
        return Estimate(problem=problem, notes=(), work_area="", locations={})


def hand_session(fp1, **config) -> Session:
    """The hand-made salad (DURATIONS, DEPS) in FloorPlan1 with the default team, not started."""
    graph = TaskGraph(tasks=tuple(SubTask.parse(t) for t in DURATIONS), deps=DEPS)
    cfg = SessionConfig(time_limit=5.0, **config)
    return Session(scene=fp1, team=default_team(), graph=graph, config=cfg, estimator=HandEstimator())


def session(fp1, replan_on=("performance", "pause", "goal_change")) -> Session:
    s = hand_session(fp1, replan_on=replan_on)
    s.start("pickup_Tomato", "human", 0.0)
    s.start("pickup_Bowl", "robot", 0.0)
    s.finish("robot", 5.0)
    return s


def starts(s: Session) -> dict[str, float]:
    return {e.task: e.start for e in s.schedule.entries}


def test_first_plan_is_the_hand_optimum(fp1):
    s = session(fp1)
    assert s.schedule.makespan == pytest.approx(18.0)
    assert starts(s)["put_Tomato_in_Bowl"] == pytest.approx(10.0)
    assert starts(s)["pickup_Lettuce"] == pytest.approx(10.0)


def test_overrun_by_30s_shifts_every_dependent_by_30s(fp1):
    s = session(fp1, replan_on=())  # re-timing alone, no re-plan allowed
    before = starts(s)
    s.advance(40.0)  # pickup_Tomato was planned to end at 10: 30 s late
    after = starts(s)
    for task in ("put_Tomato_in_Bowl", "pickup_Lettuce"):  # a dependent, and the human's next task
        assert after[task] - before[task] == pytest.approx(30.0)
    assert s.schedule.entry("pickup_Tomato").end == pytest.approx(40.0)
    assert s.schedule.makespan == pytest.approx(48.0)
    assert len(s.replans) == 1


def test_overrun_beyond_epsilon_triggers_a_performance_replan(fp1):
    s = session(fp1)
    s.advance(10.5)  # 0.5 s late: below epsilon (1 s), only re-timed
    assert len(s.replans) == 1
    assert starts(s)["put_Tomato_in_Bowl"] == pytest.approx(10.5)
    produced = s.advance(40.0)
    assert [r.trigger for r in s.replans] == ["initial", "performance"]
    assert [type(e) for e in produced] == [Progress] and produced[0].implied_total == 40.0
    assert s.learner is not None and s.learner.factor("human", "pickup") > 1.0  # learned to be slower
    for task in ("put_Tomato_in_Bowl", "pickup_Lettuce"):
        assert starts(s)[task] >= 40.0 - 1e-6
    # The same events replayed give the same plan (advance logs what it did as input events).
    again = Session(scene=fp1, team=s.team, graph=s.graph, config=s.config, estimator=HandEstimator())
    for event in s.events:
        if isinstance(event, Started | Done | Progress):
            again.apply(event)
    assert starts(again) == starts(s)


def test_a_task_that_stays_late_replans_at_doubling_overruns_not_every_tick(fp1):
    """pickup_Tomato (planned 10 s) is still running at 70 s; the clock moves in 2.5 s steps
    (a 0.25 s tick at speed 10). By hand: report when the overrun of the last report's plan
    exceeds epsilon (1 s) and the overrun already reported: at 12.5 (2.5 > 1), 17.5
    (5 > 2.5), 27.5 (10 > 7.5), 47.5 (20 > 17.5); the old rule (every overrun > epsilon)
    reported on all 24 steps. The plan never lies before now in between."""
    s = session(fp1)
    reports = []
    for step in range(1, 25):
        t = 10.0 + 2.5 * step
        reports += [e.t for e in s.advance(t) if isinstance(e, Progress)]
        assert starts(s)["pickup_Lettuce"] >= t - 1e-6 and starts(s)["put_Tomato_in_Bowl"] >= t - 1e-6
        assert s.schedule.entry("pickup_Tomato").end >= t - 1e-6
    assert reports == [12.5, 17.5, 27.5, 47.5]
    assert [r.trigger for r in s.replans] == ["initial"] + ["performance"] * 4


def test_time_passing_before_anything_is_due_changes_nothing(fp1):
    """By hand: after the robot's 5 s task the earliest moment anything can move is 10 s
    (pickup_Tomato's planned end, put_Tomato_in_Bowl's and pickup_Lettuce's planned start)."""
    s = session(fp1)
    assert s.quiet_until() == pytest.approx(10.0)
    plan = s.schedule
    assert s.advance(9.9) == [] and s.schedule is plan and s.now == pytest.approx(9.9)
    s.advance(12.5)  # now it moves: the tomato is late (and re-plans, keeping it 1 ms more)
    assert starts(s)["pickup_Lettuce"] == pytest.approx(12.5, abs=0.01)


def test_paused_person_next_task_waits_for_the_pause(fp1):
    s = session(fp1, replan_on=())
    s.finish("human", 10.0)
    s.pause("human", 10.0, 60.0)
    assert starts(s)["pickup_Lettuce"] == pytest.approx(70.0)


def test_static_baselines_keep_their_clock_times(fp1):
    graph = TaskGraph(tasks=tuple(SubTask.parse(t) for t in DURATIONS), deps=DEPS)
    config = SessionConfig(time_limit=5.0, replan_on=(), retime=False)
    s = Session(scene=fp1, team=default_team(), graph=graph, config=config, estimator=HandEstimator())
    s.start("pickup_Tomato", "human", 0.0)
    s.advance(40.0)
    assert starts(s)["put_Tomato_in_Bowl"] == pytest.approx(10.0)


def test_a_late_start_is_planned_from_when_it_began_whether_or_not_the_clock_was_read(fp1):
    """By hand: the robot starts put_Tomato_in_Bowl (8 s, planned 10-18) at 12, 2 s late. Its
    plan is 12-20 whether or not the session re-timed to 12 just before (a live server reads
    the clock before every event, a replay of the same events does not): a restart from a
    snapshot and a replay of every event hold the same plan."""
    read, replayed = session(fp1, replan_on=()), session(fp1, replan_on=())
    for s in (read, replayed):
        s.finish("human", 10.0)
    read.advance(12.0)
    for s in (read, replayed):
        s.start("put_Tomato_in_Bowl", "robot", 12.0)
    for s in (read, replayed):
        entry = s.schedule.entry("put_Tomato_in_Bowl")
        assert (entry.start, entry.end) == pytest.approx((12.0, 20.0))
    assert read.schedule.entries == replayed.schedule.entries


def test_a_person_finishing_off_plan_replans_and_pulls_the_plan_earlier(fp1):
    """By hand: the person finishes pickup_Tomato (planned 0-10) at 4, 6 s early (> epsilon,
    1 s). Re-timing alone never moves a task earlier, so the old plan still has the robot
    put the tomato in at 10-18. The re-plan at 4 does it as soon as the robot's bowl is
    picked up: 5-13, makespan 13, and the person's lettuce starts at once (4)."""
    s = hand_session(fp1)
    s.start("pickup_Tomato", "human", 0.0)
    s.start("pickup_Bowl", "robot", 0.0)
    s.finish("human", 4.0)
    assert [r.trigger for r in s.replans] == ["initial", "performance"]
    assert starts(s)["pickup_Lettuce"] == pytest.approx(4.0)
    assert starts(s)["put_Tomato_in_Bowl"] == pytest.approx(5.0)
    assert s.schedule.makespan == pytest.approx(13.0)


def test_a_person_finishing_on_plan_does_not_replan(fp1):
    """Within epsilon of the plan (10.5 for 10): nothing to re-plan, only re-timed."""
    s = session(fp1)
    s.finish("human", 10.5)
    assert [r.trigger for r in s.replans] == ["initial"]
    assert starts(s)["put_Tomato_in_Bowl"] == pytest.approx(10.5)


class EitherBowlEstimator(HandEstimator):
    """The hand-made durations, but the person can fetch the bowl too (6 s)."""

    def estimate(self, graph, scene, team) -> Estimate:
        est = super().estimate(graph, scene, team)
        bowl = est.problem.task("pickup_Bowl").replace(duration={"robot": 5.0, "human": 6.0})
        tasks = tuple(bowl if t.id == "pickup_Bowl" else t for t in est.problem.tasks)
        return est.replace(problem=est.problem.replace(tasks=tasks))


def test_a_person_starting_the_robots_task_replans_the_robot(fp1):
    """By hand: the person takes the bowl (0-6), then the tomato (6-16) and the lettuce (16-20);
    the robot, no longer fetching the bowl, puts the tomato in it (16-24)."""
    graph = TaskGraph(tasks=tuple(SubTask.parse(t) for t in DURATIONS), deps=DEPS)
    config = SessionConfig(time_limit=5.0)
    s = Session(scene=fp1, team=default_team(), graph=graph, config=config, estimator=EitherBowlEstimator())
    assert s.schedule.entry("pickup_Bowl").agent == "robot"
    s.start("pickup_Bowl", "human", 0.0)
    assert [r.trigger for r in s.replans] == ["initial", "performance"]
    bowl = s.schedule.entry("pickup_Bowl")
    assert (bowl.agent, bowl.start, bowl.end) == ("human", 0.0, 6.0)
    assert s.schedule.makespan == pytest.approx(24.0)
    assert starts(s)["put_Tomato_in_Bowl"] == pytest.approx(16.0)
