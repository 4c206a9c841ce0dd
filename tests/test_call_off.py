"""A goal change calls off a running task the new goal does not need (Session, simulator, replay)."""

import asyncio

import pytest

from heron.agents import default_team
from heron.api import benchmark_scene, benchmark_task, replay, simulate
from heron.decompose.recipes import RecipeDecomposer
from heron.session import Session, SessionConfig
from heron.simulate import simulate as run_trial
from heron.trace import format_trace


@pytest.fixture
def salad():
    scene = benchmark_scene("salad")
    return RecipeDecomposer().decompose(benchmark_task("salad")["goal"], scene), scene


def _fetching_apple(graph, scene, **config) -> tuple[Session, str | None]:
    """The robot reaches for the apple while the person opens the knife drawer; at 6 s the
    person says the salad is to be without apple. Returns the session and where the apple is."""
    s = Session(scene=scene, team=default_team(), graph=graph, config=SessionConfig(time_limit=0.5, **config))
    assert s.start("open_Drawer", "human", 1.0)
    assert s.start("pickup_Apple", "robot", 2.0)
    apple_place = s.problem.task("pickup_Apple").start_location
    s.utterance("salad without apple", 6.0)
    return s, apple_place


def test_the_apple_being_fetched_is_called_off_and_the_robot_is_free(salad):
    graph, scene = salad
    s, apple_place = _fetching_apple(graph, scene)
    assert [(e.agent, e.task, e.start, e.end) for e in s.called_off] == [("robot", "pickup_Apple", 2.0, 6.0)]
    assert "robot" not in s.running and s.running["human"].task == "open_Drawer"  # the drawer is needed
    assert "pickup_Apple" not in s.graph.ids() and "put_Apple_in_Bowl" not in s.graph.ids()
    assert s.world.busy == {"Drawer": "human"}  # the apple is nobody's: it was never picked up
    logged = [e for e in s.events if e.type == "task_called_off"]
    assert [(e.task, e.agent) for e in logged] == [("pickup_Apple", "robot")]
    # the robot stands where the apple is and works from now on, not from the pickup's end
    assert apple_place is not None and s.location["robot"] == apple_place
    robot = sorted((e for e in s.schedule.entries if e.agent == "robot"), key=lambda e: e.start)
    assert robot and robot[0].start >= 6.0 - 1e-9
    apple_end = 2.0 + s.initial[("pickup_Apple", "robot")]
    assert robot[0].start < apple_end  # it need not finish a pickup nobody wants
    assert s.results()["called_off"] == [["robot", "pickup_Apple", 2.0, 6.0]]


def test_the_task_planner_runs_only_where_the_plan_needs_it(salad, monkeypatch):
    """Decomposing and merging plan once each; the person's drawer (the knife is in it)
    is kept without planning again, since no plan reaches the knife without opening a
    drawer (`needs_step`); the apple's pickup, whose object the plan never touches, is
    called off without planning again."""
    from heron.decompose import planner

    runs = []
    real = planner.plan_goal
    monkeypatch.setattr(planner, "plan_goal", lambda *a, **k: runs.append(1) or real(*a, **k))
    graph, scene = salad
    s, _ = _fetching_apple(graph, scene)
    assert [e.task for e in s.called_off] == ["pickup_Apple"] and s.running["human"].task == "open_Drawer"
    assert len(runs) == 2


def test_the_drawer_kept_without_planning_is_what_planning_would_keep(salad, monkeypatch):
    """With the proof switched off the drawer is planned without, found needed and kept:
    the same session as with it (the same tasks called off, the same graph)."""
    from heron.decompose import planner

    graph, scene = salad
    proved, _ = _fetching_apple(graph, scene)
    monkeypatch.setattr(planner, "needs_step", lambda *_a: False)
    planned, _ = _fetching_apple(graph, scene)
    assert [e.task for e in planned.called_off] == [e.task for e in proved.called_off] == ["pickup_Apple"]
    assert planned.graph == proved.graph and planned.running["human"].task == "open_Drawer"


def test_without_call_off_the_pickup_runs_to_its_end(salad):
    graph, scene = salad
    s, _ = _fetching_apple(graph, scene, call_off_unneeded=False)
    assert s.called_off == [] and s.running["robot"].task == "pickup_Apple"
    assert "pickup_Apple" in s.graph.ids()


def test_a_running_task_the_new_goal_needs_is_kept(salad, monkeypatch):
    """The tomato of a salad with tomato: kept, and without a second run of the task
    planner (the costly part of a goal change's answer in the console)."""
    from heron.decompose import planner

    graph, scene = salad
    s = Session(scene=scene, team=default_team(), graph=graph, config=SessionConfig(time_limit=0.5))
    assert s.start("pickup_Tomato", "robot", 1.0)
    runs = []
    real = planner.plan_goal
    monkeypatch.setattr(planner, "plan_goal", lambda *a, **k: runs.append(1) or real(*a, **k))
    s.utterance("salad without apple", 4.0)
    assert s.called_off == [] and s.running["robot"].task == "pickup_Tomato"
    assert len(runs) == 2  # the instruction decomposed, then merged with the state: no third


def test_a_called_off_step_leaves_the_world_as_before(salad):
    """Putting the apple in the bowl when "no apple" is said: called off, the robot still
    holds the apple, so nothing has to take it back out of the bowl."""
    graph, scene = salad
    s = Session(scene=scene, team=default_team(), graph=graph, config=SessionConfig(time_limit=0.5))
    for task, t in (("pickup_Bowl", 0.0), ("pickup_Apple", 10.0)):
        assert s.start(task, "robot", t)
        s.finish("robot", t + 9.0)
    assert s.start("put_Apple_in_Bowl", "robot", 20.0)
    s.utterance("salad without apple", 22.0)
    assert [e.task for e in s.called_off] == ["put_Apple_in_Bowl"]
    left = [t.id for t in s.graph.tasks if t.id not in s.done]
    assert not any(t.startswith(("pickup_Apple", "put_Apple")) for t in left), left


def test_a_simulated_trial_stops_the_robot_and_replays(tmp_path):
    """Salad seed 0 with a goal change: the robot's apple pickup is stopped at the goal
    change, the robot starts its next task before that pickup would have ended, the run
    succeeds, and its log replays to the same results."""
    log = tmp_path / "run.jsonl"
    trial = simulate("make a salad", seed=0, mode="goal_change", log=log)
    s = trial.session
    assert [(e.agent, e.task) for e in s.called_off] == [("robot", "pickup_Apple")]
    off = s.called_off[0]
    said = next(e.t for e in s.events if e.type == "utterance")
    assert off.end == said
    after = min(e.start for e in s.done.values() if e.agent == "robot" and e.start >= said)
    assert after < off.start + s.initial[("pickup_Apple", "robot")]
    assert trial.results()["success"] and "pickup_Apple" not in s.done
    assert ">>> robot stops pickup_Apple: the new goal does not need it." in format_trace(s, "make a salad")
    session, _, _ = replay(log)
    assert session.results() == trial.results()
    assert [(e.agent, e.task, e.end) for e in session.called_off] == [(off.agent, off.task, off.end)]


def test_with_an_executor_nothing_is_called_off(salad):
    """An executor carries a robot task out whole as it starts, so the simulator keeps it."""
    from heron.executors.simulated import SimulatedRobot

    graph, scene = salad
    trial = run_trial(graph, scene, seed=0, mode="goal_change", executor=SimulatedRobot(speed=float("inf")))
    assert trial.session.called_off == [] and trial.results()["success"]


class Holding:
    """A robot bridge that holds its first task until it is cancelled; records the calls."""

    def __init__(self) -> None:
        self.calls: list[str] = []
        self.cancelled: list[str] = []

    async def execute(self, agent, task, locations, seconds):  # noqa: ARG002
        from heron.executors import ExecutionResult

        self.calls.append(task.id)
        if len(self.calls) == 1:
            try:
                await asyncio.sleep(3600)
            except asyncio.CancelledError:
                self.cancelled.append(task.id)
                raise
        return ExecutionResult.completed(seconds)


def test_the_console_cancels_the_robot_executor_and_says_so(tmp_path):
    """Live: the robot is fetching the apple when the person says "salad without apple";
    the executor's run is cancelled, the page's "what changed" says so, the robot goes on
    with another task, and a restart replays to the same state."""
    from tests.live_console import reopened, salad_console

    async def run() -> tuple[Holding, object, object]:
        robot = Holding()
        live = salad_console(tmp_path, speed=1000.0, executor=robot)
        live.start_robot()
        for _ in range(200):
            if robot.calls:
                break
            await asyncio.sleep(0.01)
        assert robot.calls == ["pickup_Apple"], robot.calls
        await live.apply({"type": "utterance", "text": "salad without apple"})
        for _ in range(200):
            if len(robot.calls) > 1:
                break
            await asyncio.sleep(0.01)
        live._robot_task.cancel()  # noqa: SLF001 (stop the robot loop the test started)
        await asyncio.sleep(0.05)
        rebuilt = reopened(live, speed=1000.0, executor=robot)
        return robot, live, rebuilt

    robot, live, rebuilt = asyncio.run(run())
    assert robot.cancelled == ["pickup_Apple"]
    assert len(robot.calls) > 1 and "Apple" not in robot.calls[1], robot.calls
    lines = [line for c in live.changes for line in c["lines"]]
    assert "the robot stopped pickup_Apple: the new goal does not need it" in lines
    assert [e.task for e in live.session.called_off] == ["pickup_Apple"]
    assert [e.task for e in rebuilt.session.called_off] == ["pickup_Apple"]


def test_the_console_tells_the_person_to_stop_and_refuses_a_late_done(tmp_path):
    """The person is fetching the apple when they say "salad without apple": the page says
    they can stop, and a "done" for it afterwards is refused with the reason."""
    from heron.server.live import Rejected
    from tests.live_console import salad_console

    async def run() -> tuple[object, Rejected]:
        live = salad_console(tmp_path, speed=1.0)
        await live.apply({"type": "task_started", "task": "pickup_Apple"})
        await live.apply({"type": "utterance", "text": "salad without apple"})
        with pytest.raises(Rejected) as refused:
            await live.apply({"type": "task_done"})
        return live, refused.value

    live, refused = asyncio.run(run())
    assert [(e.agent, e.task) for e in live.session.called_off] == [("human", "pickup_Apple")]
    assert live.state()["human"]["current"] is None
    lines = [line for c in live.changes for line in c["lines"]]
    assert "you can stop pickup_Apple: the new goal does not need it" in lines
    assert refused.status == 409
    assert str(refused).startswith("pickup_Apple was called off at 0:0"), str(refused)
    assert str(refused).endswith(": the new goal does not need it")
