import pytest

from heron.agents import AgentSpec, ArmSpec, Team, default_human, default_robot, default_team
from heron.estimate.physics import PhysicsEstimator
from heron.tasks import TaskGraph
from tests.conftest import corridor_scene

APPLE_NEAR = {
    "id": "Apple|+03.00|+00.90|+00.50",
    "type": "Apple",
    "pickupable": True,
    "sliceable": True,
    "position": {"x": 3.0, "y": 0.9, "z": 0.5},
}
APPLE_FAR = {
    "id": "Apple|+03.00|+00.90|+00.90",
    "type": "Apple",
    "pickupable": True,
    "sliceable": True,
    "position": {"x": 3.0, "y": 0.9, "z": 0.9},
}


def notes_by(est):
    return {(n.task, n.agent): n for n in est.notes}


def test_robot_pickup_time_by_hand():
    # Base stands at (3, 0); the apple is 0.5 m away, the arm readies 0.3 m out, so it
    # approaches 0.2 m and retreats 0.2 m: 0.4 m / 0.25 m/s = 1.6 s. Grasp = overhead 2.0
    # + 1.6 + fine-tuning 1.25 + open 0.7 + close 0.7 = 6.25 s.
    # Carry from (3, 0) to the work area's point (0, 0): 3 m straight = 5.0 s, turning from
    # facing the apple (+z) to the path (-x) 90 deg, then to the counter (-z) 90 deg:
    # 180/120 = 1.5 s, plus 1.0 s overhead = 7.5 s.
    # Release at the counter (a fixture, 0.5 m away): 0.4 m arm travel 1.6 s + 1.25 + 0.7 = 3.55 s.
    scene = corridor_scene(3.0, extra=[APPLE_NEAR])
    graph = TaskGraph.from_names(["pickup_Apple"], [])
    est = PhysicsEstimator(work_area="CounterTop|+00.00|+00.90|-00.50").estimate(
        graph, scene, Team(agents=(default_robot(),))
    )
    note = notes_by(est)[("pickup_Apple", "robot")]
    assert note.capable
    assert dict(note.parts)["grasp at Apple"] == pytest.approx(6.25)
    assert note.seconds == pytest.approx(6.25 + 7.5 + 3.55)
    assert est.problem.task("pickup_Apple").location == (
        "Apple|+03.00|+00.90|+00.50",
        "CounterTop|+00.00|+00.90|-00.50",
    )


def test_reach_rule_makes_far_objects_robot_incapable_and_is_configurable():
    scene = corridor_scene(3.0, extra=[APPLE_FAR])
    graph = TaskGraph.from_names(["pickup_Apple"], [])
    est = PhysicsEstimator().estimate(graph, scene, default_team())
    note = notes_by(est)[("pickup_Apple", "robot")]
    assert not note.capable
    assert "0.90 m" in note.reason and "max reach 0.80 m" in note.reason
    assert "robot" not in est.problem.task("pickup_Apple").duration
    assert notes_by(est)[("pickup_Apple", "human")].capable
    long_arm = AgentSpec(id="robot", kind="robot", arm=ArmSpec(max_reach=1.0))
    est = PhysicsEstimator().estimate(graph, scene, Team(agents=(long_arm,)))
    assert notes_by(est)[("pickup_Apple", "robot")].capable
    forward = AgentSpec(id="robot", kind="robot", arm=ArmSpec(mount_forward=0.2))
    est = PhysicsEstimator().estimate(graph, scene, Team(agents=(forward,)))
    assert notes_by(est)[("pickup_Apple", "robot")].capable


def test_eggs_in_the_fridge_are_beyond_the_robots_reach_on_floorplan1(fp1):
    est = PhysicsEstimator().estimate(TaskGraph.from_names(["pickup_Egg"], []), fp1, default_team())
    note = notes_by(est)[("pickup_Egg", "robot")]
    assert not note.capable and "physics:" in note.reason


def test_knife_and_stove_rules_keep_work_with_the_human(fp1):
    graph = TaskGraph.from_names(
        [
            "pickup_Mug",
            "put_Mug_in_Microwave",
            "Heat_Mug_by_Microwave",
            "pickup_Tomato",
            "slice_Tomato",
            "toggle_on_StoveBurner",
        ],
        [
            ["pickup_Mug", "put_Mug_in_Microwave"],
            ["put_Mug_in_Microwave", "Heat_Mug_by_Microwave"],
            ["pickup_Tomato", "slice_Tomato"],
        ],
    )
    est = PhysicsEstimator().estimate(graph, fp1, default_team())
    notes = notes_by(est)
    for task in ("slice_Tomato", "Heat_Mug_by_Microwave", "toggle_on_StoveBurner"):
        assert not notes[(task, "robot")].capable
        assert notes[(task, "robot")].reason.startswith("rule:")
        assert notes[(task, "human")].capable
    heat = notes[("Heat_Mug_by_Microwave", "human")]
    # press 1.0 + 60 s of microwave (data table) + press 1.0
    assert heat.seconds == pytest.approx(62.0)
    assert est.problem.task("Heat_Mug_by_Microwave").resources == ("Microwave|-00.24|+01.69|-02.53",)


def test_a_team_file_agent_takes_its_kinds_defaults(tmp_path):
    """Unset fields: the paper's robot (UR3 arm, Husky base), a person's walking pace."""
    from heron.agents import HUMAN_BASE, load_team

    path = tmp_path / "team.json"
    path.write_text('{"agents": [{"id": "ann", "kind": "human"}, {"id": "r1", "kind": "robot"}]}')
    ann, r1 = load_team(path).agents
    assert ann.base == HUMAN_BASE and ann.base.max_linear_velocity == 1.2 and ann.arm is None
    assert r1.arm == ArmSpec() and r1.base == default_robot().base and r1.base.max_linear_velocity == 1.0


def test_human_hand_times_override(fp1):
    quick = default_human().replace(hand_times={"cut": 10.0})
    est = PhysicsEstimator().estimate(
        TaskGraph.from_names(["pickup_Tomato", "slice_Tomato"], [["pickup_Tomato", "slice_Tomato"]]),
        fp1,
        Team(agents=(quick, default_robot())),
    )
    assert est.problem.task("slice_Tomato").duration == {"human": 10.0}


def test_travel_table_is_filled_for_every_agent(fp1):
    est = PhysicsEstimator().estimate(
        TaskGraph.from_names(["pickup_Tomato", "pickup_Apple"], []), fp1, default_team()
    )
    for agent in ("human", "robot"):
        table = est.problem.travel[agent]
        assert set(table.from_start) == {
            "Tomato|-00.39|+01.14|-00.81",
            "Apple|-00.47|+01.15|+00.48",
            est.work_area,
        }
        assert all(t > 0 for *_, t in table.between)
    # The robot is slower than a walking person on every leg.
    human = {(a, b): t for a, b, t in est.problem.travel["human"].between}
    robot = {(a, b): t for a, b, t in est.problem.travel["robot"].between}
    assert all(robot[k] > human[k] for k in human)


@pytest.mark.parametrize(
    ("goal", "task", "seconds"),
    [
        ("make toast", "toggle_on_Toaster", 120.0),  # the toaster toasts the bread in it
        ("make coffee", "toggle_on_CoffeeMachine", 45.0),  # the machine brews into the mug
        ("boil an egg", "Heat_Pot_by_StoveBurner", 540.0),  # not the plain pot of water's 120 s
        ("fry an egg", "Heat_Pan_by_StoveBurner", 180.0),  # not the paper's grilled vegetables' 600 s
    ],
)
def test_an_appliance_process_takes_its_cooking_time_and_its_successors_wait(goal, task, seconds):
    """The rows of data/cooking_times.yaml for these dishes; the person is free meanwhile."""
    from heron.api import plan

    result = plan(goal, "FloorPlan1", time_limit=5.0)
    process = result.problem.task(task)
    assert process.unattended == seconds
    entry = next(e for e in result.schedule.entries if e.task == task)
    after = [e for e in result.schedule.entries if (task, e.task) in set(result.problem.deps)]
    assert entry.end >= entry.start + seconds and all(e.start >= entry.end for e in after)
    assert bool(after) == task.startswith("toggle_on")  # switched off (and the toast taken) after


def test_a_scene_without_a_floor_grid_or_with_an_object_off_it_is_an_error(fp1):
    """No walking time is guessed: no grid, or a thing 998 m from it, stops with the reason."""
    from heron.api import plan
    from heron.errors import SceneError
    from heron.scene import Scene

    data = fp1.model_dump(mode="json", by_alias=True)
    with pytest.raises(SceneError, match="has no reachable_positions"):
        plan("make a salad", Scene.model_validate({**data, "reachable_positions": []}), time_limit=2.0)
    def moved(o: dict) -> dict:
        return {**o, "position": {**o["position"], "x": 1000.0}} if o["type"] == "Tomato" else o

    far = [moved(o) for o in data["objects"]]
    with pytest.raises(SceneError, match=r"\(Tomato\) in scene FloorPlan1 is 998\.\d m from the nearest"):
        plan("make a salad", Scene.model_validate({**data, "objects": far}), time_limit=2.0)


@pytest.mark.parametrize("kitchen", ["FloorPlan4", "FloorPlan9", "FloorPlan15", "FloorPlan19"])
def test_a_mug_that_starts_in_the_coffee_machine_is_still_brewed_for_45_s(kitchen):
    """In these kitchens the mug already stands in the machine, so the plan has no put;
    the machine still brews 45 s (data/cooking_times.yaml) before it is switched off:
    counting only the plan's puts gave 0 s and a 5.6 s coffee on FloorPlan19."""
    from heron.api import plan

    result = plan("make coffee", kitchen, time_limit=5.0)
    assert [t.id for t in result.graph.tasks] == ["toggle_on_CoffeeMachine", "toggle_off_CoffeeMachine"]
    assert result.problem.task("toggle_on_CoffeeMachine").unattended == 45.0
    on, off = (next(e for e in result.schedule.entries if e.task == t) for t in result.graph.ids())
    # 1 s press (physics.yaml human toggle) + 45 s brewing, then the 1 s press off
    assert on.end - on.start == pytest.approx(46.0) and off.start >= on.end
    assert result.schedule.makespan >= 47.0


def test_a_thing_taken_out_of_an_appliance_before_it_is_switched_on_is_not_processed():
    """FloorPlan19's mug is lifted out before the machine is switched on: nothing brews."""
    from heron.api import plan_graph

    graph = TaskGraph.from_paper_json(
        {
            "tasks": ["pickup_Mug", "toggle_on_CoffeeMachine"],
            "dependencies": [["pickup_Mug", "toggle_on_CoffeeMachine"]],
        }
    )
    result = plan_graph(graph, "FloorPlan19", time_limit=5.0)
    assert result.problem.task("toggle_on_CoffeeMachine").unattended == 0.0


def test_simulating_coffee_with_the_mug_in_the_machine_waits_for_the_brewing():
    """`heron simulate "make coffee" --scene FloorPlan19 --seed 1 --mode pause` ended at
    17.19 s: two presses and walking, no brewing. The 45 s now lie inside the trial."""
    from heron.api import simulate

    results = simulate("make coffee", "FloorPlan19", seed=1, mode="pause").results()
    assert results["success"] and results["final_makespan"] >= 45.0 + 2 * 1.0


def test_an_agent_start_off_the_floor_grid_is_an_error_like_an_object(fp1):
    """The start 140 m east of the easternmost floor point (same z): 140.0 m off, over the
    6 m objects get; it was accepted and the first walk timed from the nearest point."""
    from heron.api import plan
    from heron.errors import SceneError
    from heron.scene import Scene

    data = fp1.model_dump(mode="json", by_alias=True)
    east = max(fp1.reachable_positions, key=lambda p: p.x)
    start = {"x": east.x + 140.0, "y": fp1.agent_start.y, "z": east.z}
    off = r"agent_start \(.*\) in scene FloorPlan1 is 140\.0 m from the nearest"
    with pytest.raises(SceneError, match=off):
        plan("make a salad", Scene.model_validate({**data, "agent_start": start}), time_limit=2.0)
    near = {"x": east.x + 5.0, "y": fp1.agent_start.y, "z": east.z}  # 5 m: within the rule
    assert plan("make a salad", Scene.model_validate({**data, "agent_start": near}), time_limit=2.0)
