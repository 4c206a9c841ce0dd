"""Robot executors: the registry, the blocking adapter, and a failure the Session re-plans around."""

from __future__ import annotations

import asyncio
import math
import sys
from pathlib import Path

import pytest

from heron.agents import default_team
from heron.api import decompose, resolve_scene
from heron.errors import ExecutorError
from heron.executors import ExecutionResult, get_executor, register, run_blocking
from heron.executors.simulated import SimulatedRobot
from heron.grounding import Grounding
from heron.session import Session, SessionConfig
from heron.simulate import simulate
from heron.tasks import SubTask

FAST = SessionConfig(time_limit=0.5)
REPO = Path(__file__).resolve().parent.parent
HERE = Grounding(start="A", end="B", obj="A")


class FailFirst:
    """Fails the first robot task it is given, completes the rest; records every call."""

    def __init__(self, reason: str = "gripper slipped") -> None:
        self.reason = reason
        self.calls: list[tuple[str, str, str, float]] = []

    async def execute(
        self, agent: str, task: SubTask, locations: Grounding, seconds: float
    ) -> ExecutionResult:
        self.calls.append((agent, task.id, locations.obj, seconds))
        if len(self.calls) == 1:
            return ExecutionResult.failed(seconds / 2, self.reason)
        return ExecutionResult.completed(seconds)


def test_registry_builds_by_name_and_by_module_spec():
    robot = get_executor("simulated", speed=math.inf)
    assert isinstance(robot, SimulatedRobot) and robot.speed == math.inf
    robot = get_executor("heron.executors.simulated:SimulatedRobot", speed=2.0)
    assert isinstance(robot, SimulatedRobot) and robot.speed == 2.0
    register("fail-first", "tests.test_executors:FailFirst")
    assert isinstance(get_executor("fail-first"), FailFirst)
    thor = get_executor("ai2thor", backend="fake", speed=math.inf)
    assert type(thor).__name__ == "AI2ThorExecutor" and thor.controller.agent_count == 2
    with pytest.raises(ExecutorError, match="does not take option 'sped'; it takes: speed"):
        get_executor("simulated", sped=2.0)


def test_registry_errors_name_the_problem(tmp_path, monkeypatch):
    with pytest.raises(ExecutorError, match="unknown executor 'simulatd'; available: simulated"):
        get_executor("simulatd")
    with pytest.raises(ExecutorError, match="needs 'no_such_module', which is not installed"):
        get_executor("no_such_module:Robot")
    with pytest.raises(ExecutorError, match="has no attribute 'Robot'"):
        get_executor("heron.executors.simulated:Robot")
    (tmp_path / "needs_extra.py").write_text("import heron_missing_pkg_xyz\nclass R: ...\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    register("needs-extra", "needs_extra:R", extra="bridge")
    with pytest.raises(
        ExecutorError, match=r"needs 'heron_missing_pkg_xyz'.*pip install 'heron-hrc\[bridge\]'"
    ):
        get_executor("needs-extra")
    sys.modules.pop("needs_extra", None)
    with pytest.raises(ExecutorError, match="'os:path' names a module, which cannot be built"):
        get_executor("os:path")
    (tmp_path / "needs_args.py").write_text(
        "class R:\n    def __init__(self, host):\n        self.host = host\n"
        "class Broken:\n    def __init__(self):\n        raise TypeError('a bug of its own')\n"
    )
    with pytest.raises(ExecutorError, match=r"cannot be built with no arguments: .*missing 1 required"):
        get_executor("needs_args:R")
    with pytest.raises(TypeError, match="a bug of its own"):  # not mistaken for a missing argument
        get_executor("needs_args:Broken")
    sys.modules.pop("needs_args", None)
    with pytest.raises(ExecutorError, match=r"is not of the form 'package\.module:attribute'"):
        register("bad", "just_a_name")


def test_a_bridge_whose_import_fails_is_one_error_saying_how_to_get_the_module(tmp_path, monkeypatch):
    """rclpy is imported when the bridge is built and comes from a ROS 2 install, not pip."""
    monkeypatch.setitem(sys.modules, "rclpy", None)  # absent, whether or not ROS 2 is installed here
    monkeypatch.syspath_prepend(str(REPO / "examples" / "ros2_bridge"))
    with pytest.raises(
        ExecutorError,
        match=r"executor 'heron_ros2_bridge:Ros2ActionExecutor' needs 'rclpy', which is not installed; "
        r"it comes with ROS 2, not from pip: source your ROS 2 install first \(source /opt/ros/",
    ):
        get_executor("heron_ros2_bridge:Ros2ActionExecutor")
    (tmp_path / "bridge_at_import.py").write_text("from rclpy.action import ActionClient\nclass B: ...\n")
    (tmp_path / "bridge_bad_name.py").write_text("from os import no_such_name\nclass B: ...\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ExecutorError, match=r"needs 'rclpy', which is not installed; it comes with ROS 2"):
        get_executor("bridge_at_import:B")
    with pytest.raises(ExecutorError, match="'bridge_bad_name:B' cannot be imported: cannot import name"):
        get_executor("bridge_bad_name:B")
    with pytest.raises(
        ExecutorError, match=r"needs 'no_such_bridge', .*put the folder that holds it on PYTHONPATH"
    ):
        get_executor("no_such_bridge:B")
    for name in ("bridge_at_import", "bridge_bad_name", "heron_ros2_bridge"):
        sys.modules.pop(name, None)


def test_the_ai2thor_executor_on_stand_ins_opens_the_real_kitchen():
    from heron.executors.ai2thor import AI2ThorExecutor

    thor = AI2ThorExecutor(resolve_scene("FloorPlan1+Flour=Bottle+Sugar=PepperShaker"), backend="fake")
    assert thor.controller.scene_name == "FloorPlan1"
    assert thor.ids("Flour|-01.00|+00.90|+00.50") == "Bottle|-01.00|+00.90|+00.50"


def test_blocking_adapter_runs_the_coroutine_and_checks_the_answer():
    result = run_blocking(SimulatedRobot(speed=math.inf), "robot", SubTask.parse("slice_Tomato"), HERE, 7.5)
    assert result == ExecutionResult(status="completed", seconds=7.5)

    class Wrong:
        async def execute(self, agent, task, locations, seconds):  # noqa: ARG002 (the Protocol's signature)
            return True

    with pytest.raises(ExecutorError, match="returned bool, not an ExecutionResult"):
        run_blocking(Wrong(), "robot", SubTask.parse("slice_Tomato"), HERE, 1.0)


def _session() -> Session:
    scene = resolve_scene("FloorPlan1")
    return Session(scene=scene, team=default_team(), graph=decompose("make a salad", scene), config=FAST)


def test_a_failed_robot_task_is_replanned_onto_the_human():
    s = _session()
    task = s.remaining_for("robot")[0]
    assert s.preds_done(task) and s.start(task, "robot", 0.0)
    s.execution_failed(task, "robot", 3.0, "PickupObject failed: object not visible")
    assert s.replans[-1].trigger == "execution_failure"
    assert task in s.remaining_for("human") and task not in s.remaining_for("robot")
    assert s.execution_failures == [f"{task} on robot at 3.00s: PickupObject failed: object not visible"]
    assert s.stopped is None and not s.finished()
    assert s.results()["execution_failures"] == s.execution_failures


def test_a_task_nobody_else_can_do_stops_the_session_with_the_reason():
    s = _session()
    task = s.remaining_for("robot")[0]
    s.start(task, "robot", 0.0)
    s.execution_failed(task, "robot", 1.0, "arm fault")
    s.start(task, "human", 2.0)
    s.execution_failed(task, "human", 4.0, "dropped it")
    assert (
        s.finished()
        and s.stopped == f"{task} failed on human (dropped it) and no other agent can do it; stopping"
    )
    assert s.results()["success"] is False and s.stopped in s.results()["failures"]


def test_simulator_hands_robot_tasks_to_the_executor_and_recovers_from_a_failure():
    scene = resolve_scene("FloorPlan1")
    graph = decompose("make a salad", scene)
    robot = FailFirst()
    trial = simulate(graph, scene, seed=3, config=FAST, executor=robot)
    res = trial.results()
    failed_task = robot.calls[0][1]
    assert res["goal_met"] and res["checklist_complete"]
    assert len(res["execution_failures"]) == 1
    assert res["execution_failures"][0].startswith(f"{failed_task} on robot at ")
    assert trial.session.done[failed_task].agent == "human"
    robot_done = sorted(t for t, e in trial.session.done.items() if e.agent == "robot")
    assert sorted(c[1] for c in robot.calls[1:]) == robot_done


def test_console_session_runs_with_an_executor_that_fails_once(tmp_path):
    from tests.live_console import reopened, salad_console, work_as_the_person

    async def run() -> dict:
        robot = FailFirst("PutObject failed: receptacle full")
        live = salad_console(tmp_path, speed=1000.0, executor=robot)
        live.start_robot()
        await work_as_the_person(live, 400)
        live._robot_task.cancel()  # noqa: SLF001 (stop the robot loop the test started)
        rebuilt = reopened(live, speed=1000.0, executor=robot)  # a restart replays
        assert rebuilt.session.results() == live.session.results()
        return {"state": live.state(), "calls": robot.calls, "events": live.store.events("s1")}

    out = asyncio.run(run())
    st, calls = out["state"], out["calls"]
    assert st["finished"] and st["results"]["goal_met"], st["results"]
    failed = calls[0][1]
    assert st["results"]["execution_failures"][0].endswith("PutObject failed: receptacle full")
    assert [d["agent"] for d in st["done"] if d["task"] == failed] == ["human"]
    assert any(e["type"] == "execution_failed" and e["task"] == failed for e in out["events"])


# ---------------------------------------------------------------------- AI2-THOR on the fake controller
class Flaky:
    """A controller whose first `action` (by `agent`) fails with `message`, as AI2-THOR reports it."""

    def __init__(self, inner, action: str, message: str, agent: int | None = None) -> None:
        self.inner, self.action, self.message, self.agent, self.fired = inner, action, message, agent, False

    @property
    def last_event(self):
        return self.inner.last_event

    def step(self, payload: dict):
        from heron.executors.fake_thor import FakeEvent

        mine = self.agent is None or payload.get("agentId") == self.agent
        if payload["action"] == self.action and mine and not self.fired:
            self.fired = True
            meta = {
                **self.inner.last_event.metadata,
                "lastActionSuccess": False,
                "errorMessage": self.message,
            }
            return FakeEvent(meta, self.inner.last_event.events)
        return self.inner.step(payload)


def _thor(controller=None):
    from heron.executors.ai2thor import AI2ThorExecutor

    return AI2ThorExecutor(scene="FloorPlan1", controller=controller, backend="fake", speed=math.inf)


def _fake():
    from heron.executors.fake_thor import FakeController

    return FakeController(scene="FloorPlan1", agentCount=2, snapToGrid=False)


def test_simulator_plays_both_agents_on_the_ai2thor_fake_and_the_goal_holds_there():
    from heron.executors.thor_stream import goal_unmet

    scene = resolve_scene("FloorPlan1")
    graph = decompose("make a salad", scene)
    thor = _thor()
    trial = simulate(graph, scene, seed=1, config=FAST, executor=thor, executor_agents="all")
    res = trial.results()
    assert res["success"] and res["execution_failures"] == []
    history = thor.controller.history
    assert history and all(h["success"] for h in history), [h for h in history if not h["success"]][:1]
    assert {h["agentId"] for h in history} == {0, 1}
    sliced = [h["objectId"] for h in history if h["action"] == "PickupObject" and "Sliced_" in h["objectId"]]
    assert len(sliced) == 3  # each ingredient goes into the bowl as its first piece
    objects = thor.controller.last_event.metadata["objects"]
    assert goal_unmet(objects, [str(c) for c in graph.goal.conditions], {}) == []


def test_an_ai2thor_failure_is_replanned_onto_the_other_agent():
    scene = resolve_scene("FloorPlan1")
    graph = decompose("make a salad", scene)
    flaky = Flaky(_fake(), "PickupObject", "The gripper slipped", agent=1)  # agentId 1: the robot
    trial = simulate(graph, scene, seed=1, config=FAST, executor=_thor(flaky), executor_agents="all")
    res = trial.results()
    assert flaky.fired and res["goal_met"] and res["checklist_complete"]
    (failure,) = res["execution_failures"]
    task = failure.split(" on robot at ")[0]
    assert failure.endswith(": AI2-THOR PickupObject failed: The gripper slipped")
    assert trial.session.done[task].agent == "human"
    assert [r.trigger for r in trial.session.replans].count("execution_failure") == 1


def test_a_failure_on_a_task_only_the_person_can_do_stops_with_the_reason():
    scene = resolve_scene("FloorPlan1")
    graph = decompose("make a salad", scene)
    flaky = Flaky(_fake(), "SliceObject", "The knife slipped")
    trial = simulate(graph, scene, seed=1, config=FAST, executor=_thor(flaky), executor_agents="all")
    res = trial.results()
    assert not res["success"] and res["failures"] == [trial.session.stopped]
    assert trial.session.stopped.endswith(
        "failed on human (AI2-THOR SliceObject failed: The knife slipped) "
        "and no other agent can do it; stopping"
    )


def test_a_task_ai2thor_refuses_for_everyone_stops_the_trial_with_its_message():
    scene = resolve_scene("FloorPlan1")
    graph = decompose("make a fruit bowl", scene)
    fake = _fake()
    apple, drawer = "Apple|-00.47|+01.15|+00.48", "Drawer|-01.56|+00.84|-00.20"
    fake.objects[apple]["parent"] = (
        drawer  # AI2-THOR's apple is shut in a drawer; HERON's world does not know
    )
    trial = simulate(graph, scene, seed=0, config=FAST, executor=_thor(fake), executor_agents="all")
    res = trial.results()
    assert not res["success"] and trial.session.stopped is not None
    assert len(res["execution_failures"]) == 2
    assert all(f"is not visible: it is inside the closed {drawer}" in f for f in res["execution_failures"])
    assert trial.session.stopped.startswith("pickup_Apple failed on ")
    assert trial.session.stopped.endswith("and no other agent can do it; stopping")


def test_console_robot_runs_on_the_ai2thor_fake_with_an_injected_failure(tmp_path):
    flaky = Flaky(_fake(), "PickupObject", "Hand is blocked")
    # The person's steps come from the console and are not acted out on the controller: the
    # drawer holding the knife, which the person opens first, is open there from the start,
    # so a plan that sends the robot for the knife (once it has learned its pickups are
    # quick) is not refused by a drawer only the controller thinks closed.
    flaky.inner.objects["Drawer|-01.56|+00.84|-00.20"]["isOpen"] = True
    thor = _thor(flaky)

    from tests.live_console import salad_console, work_as_the_person

    async def run() -> dict:
        live = salad_console(tmp_path, speed=1000.0, executor=thor)
        live.start_robot()
        await work_as_the_person(live, 600)
        live._robot_task.cancel()  # noqa: SLF001 (stop the robot loop the test started)
        return live.state()

    st = asyncio.run(run())
    assert st["finished"]
    failures = st["results"]["execution_failures"]
    assert flaky.fired and failures[0].endswith(": AI2-THOR PickupObject failed: Hand is blocked")
    robot_done = [d["task"] for d in st["done"] if d["agent"] == "robot"]
    history = flaky.inner.history
    assert robot_done and all(h["agentId"] == 1 for h in history)
    # every robot task reported done was carried out on the controller without a refused action
    assert all(h["success"] for h in history), [h for h in history if not h["success"]][:1]


def test_a_goal_change_acted_out_on_the_fake_ends_with_the_new_goal_there():
    from heron.executors.thor_stream import goal_unmet

    scene = resolve_scene("FloorPlan1")
    thor = _thor()
    trial = simulate(
        decompose("make a salad", scene),
        scene,
        seed=2,
        mode="goal_change",
        config=FAST,
        executor=thor,
        executor_agents="all",
    )
    goal = [str(c) for c in trial.session.graph.goal.conditions]
    assert "Apple not in Bowl" in goal and trial.results()["success"]
    assert all(h["success"] for h in thor.controller.history)
    assert goal_unmet(thor.controller.last_event.metadata["objects"], goal, {}) == []


def test_the_ai2thor_executor_keeps_the_stove_on_for_the_cooking_as_the_export_does():
    """Chicken with grilled vegetables on FloorPlan1 with stand-ins, both agents on the fake:
    Heat_Pot_by_StoveBurner is 2 s at the knob, then 900 s of boiling on its own
    (cooking_times.yaml), while the vegetables are fetched, sliced and put in the pan. Its
    knob goes on in the task and off at its end, after the boiling, with the work done
    meanwhile between (it used to be switched off at once)."""
    from heron.executors import end_blocking
    from heron.grounding import ground_graph

    scene = resolve_scene("FloorPlan1+standins", goal="make chicken with grilled vegetables")
    graph = decompose("make chicken with grilled vegetables", scene)
    thor = _thor_on(scene)
    trial = simulate(graph, scene, seed=1, config=FAST, executor=thor, executor_agents="all")
    assert trial.results()["success"], trial.results()["failures"]
    heat = trial.session.done["Heat_Pot_by_StoveBurner"]
    assert trial.session.problem.task(heat.task).unattended == pytest.approx(900.0)
    meanwhile = sorted(e.task for e in trial.session.done.values() if heat.start < e.start < heat.end)
    assert "slice_Potato" in meanwhile and "put_Potato_in_Pan" in meanwhile
    history = thor.controller.history
    knob = next(h["objectId"] for h in history if h["action"] == "ToggleObjectOn")
    acts = [(h["action"], h.get("objectId", "")) for h in history]
    on, off = acts.index(("ToggleObjectOn", knob)), acts.index(("ToggleObjectOff", knob))
    slicing = next(i for i, (a, oid) in enumerate(acts) if a == "SliceObject" and "Potato" in oid)
    assert on < slicing < off  # on while the potato is sliced (900 s of boiling), off after
    switched = {oid for a, oid in acts if a == "ToggleObjectOn"}
    assert not any(thor.controller.objects[oid]["isToggled"] for oid in switched) and thor.kept_on == {}
    # One call by itself: on after the task's actions, off only when the task is over.
    fresh, g = _thor_on(scene), ground_graph(graph, scene)
    for step in ("pickup_Pot", "put_Chicken_in_Pot", "put_Pot_on_StoveBurner"):
        if step == "put_Chicken_in_Pot":
            assert run_blocking(fresh, "human", graph.get("pickup_Chicken"), g["pickup_Chicken"], 5.0).ok
        assert run_blocking(fresh, "human", graph.get(step), g[step], 5.0).ok
    task = graph.get("Heat_Pot_by_StoveBurner")
    assert run_blocking(fresh, "human", task, g[task.id], 902.0).ok
    assert fresh.controller.objects[knob]["isToggled"] and list(fresh.kept_on) == [task.id]
    end_blocking(fresh, "human", task)
    assert not fresh.controller.objects[knob]["isToggled"] and fresh.kept_on == {}


def _thor_on(scene):
    from heron.executors.ai2thor import AI2ThorExecutor

    return AI2ThorExecutor(scene=scene, backend="fake", speed=math.inf)
