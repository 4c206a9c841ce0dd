"""The AI2-THOR export replays on the fake controller; wrong streams are rejected by it."""

from __future__ import annotations

import copy
import importlib.util
import json

import pytest

from heron.api import export_ai2thor, plan, resolve_scene
from heron.errors import ExecutorError
from heron.executors.fake_thor import FakeController
from heron.executors.thor_actions import Act, Goto, Standing, intents, knob_for
from heron.executors.thor_stream import ThorIds, _back_in_place, open_controller, proxies_of, replay_stream
from heron.tasks import SubTask

#: The four paper tasks on their benchmark scenes, and the other dishes on FloorPlan1.
CASES = [
    ("make a salad", "FloorPlan1:salad"),
    ("bake a bread", "FloorPlan1:baking"),
    ("cook chicken with grilled vegetable", "FloorPlan1:chicken"),
    ("make tomato pasta", "FloorPlan1:pasta"),
    ("make coffee", "FloorPlan1"),
    ("make toast", "FloorPlan1"),
    ("make a fruit bowl", "FloorPlan1"),
    ("make a sandwich", "FloorPlan1"),
    ("fry an egg", "FloorPlan1"),
    # stand-ins HERON chooses (`--standins`): relabelled objects of the real kitchen
    ("make tomato pasta", "FloorPlan1+standins"),
    ("make chicken with grilled vegetables", "FloorPlan1+standins"),
    ("bake a cake", "FloorPlan1+standins"),
]
FAR_WORK_AREA = "CounterTop|-01.87|+00.95|-01.21"  # 2.1 m from where FloorPlan1's bowl stands


@pytest.fixture(scope="module")
def exports() -> dict[tuple[str, str], dict]:
    return {case: export_ai2thor(*case) for case in CASES}


def _contents(ctrl: FakeController, receptacle_type: str) -> list[str]:
    return sorted(
        o["objectType"]
        for oid, o in ctrl.objects.items()
        if any(ctrl.objects[c]["objectType"] == receptacle_type for c in ctrl.chain(oid))
    )


@pytest.mark.parametrize("case", CASES, ids=[f"{g}@{s}" for g, s in CASES])
def test_export_replays_with_every_action_succeeding_and_the_goal_met(exports, case):
    data = exports[case]
    assert data["controller"]["agentCount"] == 2 and data["controller"]["scene"] == "FloorPlan1"
    times = [s["t"] for s in data["steps"] if s["type"] == "action"]
    assert times == sorted(times)
    waited = sum(s["seconds"] for s in data["steps"] if s["type"] == "wait")
    assert waited == pytest.approx(times[-1], abs=0.01)
    assert {s["step"]["agentId"] for s in data["steps"] if s["type"] == "action"} == {0, 1}
    ctrl = open_controller(data, backend="fake")
    seen: list[tuple[int, int]] = []
    outcome = replay_stream(data, ctrl, progress=lambda done, total: seen.append((done, total)))
    assert outcome.ok, outcome.summary()
    assert outcome.actions == outcome.total == len(times)
    assert seen == [(n, len(times)) for n in range(len(times) + 1)]  # the CLI's progress bar
    assert all(h["success"] for h in ctrl.history)
    assert data["goal_conditions"] and not outcome.unmet


def test_salad_ends_with_one_piece_of_each_ingredient_in_the_bowl(exports):
    data = exports[("make a salad", "FloorPlan1:salad")]
    ctrl = open_controller(data, backend="fake")
    assert replay_stream(data, ctrl).ok
    assert _contents(ctrl, "Bowl") == ["AppleSliced", "LettuceSliced", "TomatoSliced"]
    steps = [s["step"] for s in data["steps"] if s.get("task") == "put_Tomato_in_Bowl"]
    moved = [s["objectId"] for s in steps if "objectId" in s]
    assert moved[0] == "Tomato|-00.39|+01.14|-00.81|TomatoSliced_0"  # the piece, not the gone tomato


def test_stand_ins_are_written_with_ai2thor_ids(exports):
    data = exports[("cook chicken with grilled vegetable", "FloorPlan1:chicken")]
    assert data["proxies"] == {"Chicken": "Bread"}
    ids = {s["step"].get("objectId", "") for s in data["steps"] if s["type"] == "action"}
    assert not any(i.startswith("Chicken") for i in ids) and any(i.startswith("Bread|") for i in ids)
    ctrl = open_controller(data, backend="fake")
    assert replay_stream(data, ctrl).ok
    assert _contents(ctrl, "Pot") == ["Bread"]
    assert all(
        ctrl.objects[oid]["heated"] for oid, o in ctrl.objects.items() if o["objectType"] in ("Pot", "Bread")
    )


def test_an_old_id_after_slicing_is_rejected(exports):
    bad = copy.deepcopy(exports[("make a salad", "FloorPlan1:salad")])
    for s in bad["steps"]:
        if s["type"] == "action" and "|TomatoSliced_0" in s["step"].get("objectId", ""):
            s["step"]["objectId"] = s["step"]["objectId"].split("|TomatoSliced_0")[0]
    outcome = replay_stream(bad, open_controller(bad, backend="fake"))
    assert not outcome.ok and outcome.task == "put_Tomato_in_Bowl"
    assert outcome.error == "Object ID appears to be invalid: Tomato|-00.39|+01.14|-00.81 is not in the scene"


def test_a_teleport_to_where_the_bowl_stood_before_it_was_moved_is_rejected():
    scene = resolve_scene("FloorPlan1")
    data = export_ai2thor("make a salad", scene, work_area=FAR_WORK_AREA)
    assert replay_stream(data, open_controller(data, backend="fake")).ok
    bowl = scene.of_type("Bowl")[0]
    steps = data["steps"]
    to_bowl = [
        i
        for i, s in enumerate(steps)
        if s.get("task") == "put_Tomato_in_Bowl" and s["step"]["action"] == "TeleportFull"
    ][1]
    agent = steps[to_bowl]["step"]["agentId"]
    bad = copy.deepcopy(data)
    stale = Standing(scene).pose(Goto(bowl.id, bowl.position.x, bowl.position.z), agent, [])
    bad["steps"][to_bowl]["step"] = {**stale, "agentId": agent}
    outcome = replay_stream(bad, open_controller(bad, backend="fake"))
    assert not outcome.ok and outcome.action["action"] == "PutObject" and outcome.task == "put_Tomato_in_Bowl"
    assert "beyond visibilityDistance 1.5" in outcome.error


def test_a_second_agent_needs_agent_count_two(exports):
    bad = copy.deepcopy(exports[("make coffee", "FloorPlan1")])
    bad["controller"]["agentCount"] = 1
    outcome = replay_stream(bad, open_controller(bad, backend="fake"))
    assert outcome.failed_step == 1
    assert outcome.error == "agentId 1 is out of range: the controller has agentCount=1"


def test_fake_controller_rules_from_the_documentation():
    c = FakeController(scene="FloorPlan1", agentCount=1)
    drawer, knife = "Drawer|-01.56|+00.84|-00.20", "Knife|-01.70|+00.79|-00.22"
    tomato = "Tomato|-00.39|+01.14|-00.81"
    assert not c.step(action="PickupObject", objectId=tomato).metadata["lastActionSuccess"]  # 1.9 m away
    assert "beyond visibilityDistance 1.5" in c.last_event.metadata["errorMessage"]
    assert c.step(action="PickupObject", objectId=tomato, forceAction=True).metadata["lastActionSuccess"]
    assert not c.step(action="PickupObject", objectId=knife, forceAction=True).metadata["lastActionSuccess"]
    assert "hand is not empty" in c.last_event.metadata["errorMessage"]
    assert not c.step(action="PutObject", objectId=drawer, forceAction=True).metadata["lastActionSuccess"]
    assert "closed" in c.last_event.metadata["errorMessage"]
    assert c.step(action="OpenObject", objectId=drawer, forceAction=True).metadata["lastActionSuccess"]
    assert c.step(action="PutObject", objectId=drawer, forceAction=True).metadata["lastActionSuccess"]
    assert c.objects[tomato]["parent"] == drawer
    assert c.step(action="SliceObject", objectId=tomato, forceAction=True).metadata["lastActionSuccess"]
    assert tomato not in c.objects
    assert {o for o in c.objects if o.startswith(tomato)} == {
        f"{tomato}|TomatoSliced_0",
        f"{tomato}|TomatoSliced_1",
    }
    assert not c.step(action="Fly").metadata["lastActionSuccess"]


def test_fake_controller_visibility_needs_an_open_container_and_the_right_heading():
    snapping = FakeController(scene="FloorPlan1")  # AI2-THOR's default snapToGrid=True: headings by 90
    pose = Standing(resolve_scene("FloorPlan1")).pose(
        Goto("Knife|-01.70|+00.79|-00.22", -1.7018, -0.2228), 0, []
    )
    assert pose["rotation"]["y"] % 90 != 0 and not snapping.step(pose).metadata["lastActionSuccess"]
    c = FakeController(scene="FloorPlan1", snapToGrid=False)
    drawer, knife = "Drawer|-01.56|+00.84|-00.20", "Knife|-01.70|+00.79|-00.22"
    pose = Standing(resolve_scene("FloorPlan1")).pose(Goto(knife, -1.7018, -0.2228), 0, [])
    assert c.step({**pose, "rotation": {"y": (pose["rotation"]["y"] + 180) % 360}}).metadata[
        "lastActionSuccess"
    ]
    assert not c.step(action="OpenObject", objectId=drawer).metadata["lastActionSuccess"]
    assert "degrees off the heading" in c.last_event.metadata["errorMessage"]
    assert c.step(pose).metadata["lastActionSuccess"]
    assert not c.step(action="PickupObject", objectId=knife).metadata["lastActionSuccess"]
    assert (
        c.last_event.metadata["errorMessage"] == f"{knife} is not visible: it is inside the closed {drawer}"
    )
    assert c.step(action="OpenObject", objectId=drawer).metadata["lastActionSuccess"]
    assert c.step(action="PickupObject", objectId=knife).metadata["lastActionSuccess"]


def test_a_picked_up_bowl_takes_its_contents_and_a_knob_heats_the_pot():
    c = FakeController(scene="FloorPlan1")
    bowl, apple = "Bowl|+00.27|+01.10|-00.75", "Apple|-00.47|+01.15|+00.48"
    c.step(action="PickupObject", objectId=apple, forceAction=True)
    c.step(action="PutObject", objectId=bowl, forceAction=True)
    c.step(action="PickupObject", objectId=bowl, forceAction=True)
    assert (
        c.position(apple)
        == c.position(bowl)
        == (c.agents[0]["position"]["x"], 0.901, c.agents[0]["position"]["z"])
    )
    pot, burner = "Pot|-01.22|+00.90|-02.36", "StoveBurner|-00.47|+00.92|-02.58"
    knob = next(k for k, ids in c.controls.items() if burner in ids)
    c.step(action="PutObject", objectId=pot, forceAction=True)  # the bowl (and apple) into the pot
    c.step(action="PickupObject", objectId=pot, forceAction=True)
    c.step(action="PutObject", objectId=burner, forceAction=True)
    assert not c.objects[apple]["heated"]
    assert c.step(action="ToggleObjectOn", objectId=knob, forceAction=True).metadata["lastActionSuccess"]
    assert c.objects[burner]["isToggled"] and all(c.objects[o]["heated"] for o in (pot, bowl, apple))


def test_cli_replays_an_export_and_says_how_to_install_ai2thor(run_cli, tmp_path):
    path = tmp_path / "coffee.json"
    code, out, _ = run_cli("export", "make coffee", "--out", path)
    assert code == 0 and "14 controller.step payloads written" in out
    code, out, err = run_cli("replay-thor", path, "--controller", "fake", "--speed", "1000")
    assert code == 0 and "[fake] all 14 actions succeeded and the goal holds" in out
    assert "14/14" in err  # the progress bar, on stderr
    data = json.loads(path.read_text())
    pick = next(s for s in data["steps"] if s["type"] == "action" and s["step"]["action"] == "PickupObject")
    pick["step"]["objectId"] = "Mug|nowhere"
    path.write_text(json.dumps(data))
    code, out, _ = run_cli("replay-thor", path, "--controller", "fake", "--speed", "1000")
    assert code == 1 and "Mug|nowhere is not in the scene" in out
    code, _, err = run_cli("replay-thor", tmp_path / "missing.json", "--controller", "fake")
    assert code == 2 and "file not found" in err
    assert "actions" not in err  # refused before any work: no empty progress bar above it
    if importlib.util.find_spec("ai2thor") is None:
        code, _, err = run_cli("replay-thor", path)
        assert code == 2 and "pip install 'heron-hrc[ai2thor]'" in err


def test_cli_simulation_acted_out_on_the_fake_with_stand_ins(run_cli):
    code, out, _ = run_cli("simulate", "cook chicken with grilled vegetable", "--thor", "fake", "--json")
    assert code == 0, out
    data = json.loads(out)
    assert data["success"] and data["execution_failures"] == [] and data["goal_met"]


BURNER, KNOB = "StoveBurner|-00.04|+00.92|-02.37", "StoveKnob|-00.02|+00.88|-02.19"  # FloorPlan1's pair


@pytest.mark.parametrize(
    ("case", "heron_scene", "proxies"),
    [
        (("make tomato pasta", "FloorPlan1+standins"), "FloorPlan1+Pasta=Bread", {"Pasta": "Bread"}),
        (
            ("make chicken with grilled vegetables", "FloorPlan1+standins"),
            "FloorPlan1+Chicken=Bread",
            {"Chicken": "Bread"},
        ),
        (
            ("bake a cake", "FloorPlan1+standins"),
            "FloorPlan1+Flour=Bottle+Sugar=PepperShaker",
            {"Flour": "Bottle", "Sugar": "PepperShaker"},
        ),
    ],
)
def test_stand_in_scenes_are_written_for_the_real_kitchen(exports, case, heron_scene, proxies):
    """The controller gets FloorPlan1 and AI2-THOR's ids; the relabelling stays HERON's."""
    data = exports[case]
    assert (data["scene"], data["controller"]["scene"], data["heron_scene"]) == (
        "FloorPlan1",
        "FloorPlan1",
        heron_scene,
    )
    assert data["proxies"] == proxies
    ids = [s["step"].get("objectId", "") for s in data["steps"] if s["type"] == "action"]
    assert not any(i.split("|")[0] in proxies for i in ids)
    assert all(i.split("|")[0] in FakeController(scene="FloorPlan1").types for i in ids if i)
    real = {old for old in proxies.values()}
    assert real <= {i.split("|")[0] for i in ids}


def test_the_ids_of_a_relabelled_scene_map_back_by_its_name():
    bench = resolve_scene("FloorPlan1:pasta")
    both = bench.replace(name="FloorPlan1:pasta+Flour=Bottle")
    assert proxies_of(both) == {"Pasta": "Bread", "Flour": "Bottle"}
    assert proxies_of(resolve_scene("FloorPlan1")) == {}
    ids = ThorIds(proxies_of(both))
    assert ids("Pasta|+00.41|+01.10|+00.35|PastaSliced_1") == "Bread|+00.41|+01.10|+00.35|BreadSliced_1"
    assert ids("Flour|+01.00|+00.90|-02.00") == "Bottle|+01.00|+00.90|-02.00"
    assert ids.type_of("Bread|+00.41|+01.10|+00.35|BreadSliced_1") == "BreadSliced"
    for name in ("FloorPlan1", "FloorPlan1:pasta", "FloorPlan1+Pasta=Bread", "FloorPlan1:pasta+Flour=Bottle"):
        assert knob_for(name, BURNER) == KNOB


def test_a_heating_step_without_a_switch_is_an_error_naming_it():
    heat = SubTask(verb="heat", obj="Pot", target="StoveBurner")
    with pytest.raises(ExecutorError, match="Heat_Pot_by_StoveBurner: the Pot is not in or on an appliance"):
        intents(heat, "Pot|1", None, None, lambda _: (0.0, 0.0))
    put = SubTask(verb="put_on", obj="Pot", target="StoveBurner")
    with pytest.raises(ExecutorError, match="put_Pot_on_StoveBurner: no receptacle"):
        intents(put, "Pot|1", None, None, lambda _: (0.0, 0.0))


#: (goal, scene, the process, its seconds in heron/data/cooking_times.yaml)
PROCESSES = [
    ("fry an egg", "FloorPlan1", "Heat_Pan_by_StoveBurner", 180.0),
    ("bake a cake", "FloorPlan1+standins", "Heat_Mug_by_Microwave", 60.0),
    ("make toast", "FloorPlan1", "toggle_on_Toaster", 120.0),
    ("make coffee", "FloorPlan1", "toggle_on_CoffeeMachine", 45.0),
    ("make chicken with grilled vegetables", "FloorPlan1+standins", "Heat_Pot_by_StoveBurner", 900.0),
    ("make chicken with grilled vegetables", "FloorPlan1+standins", "Heat_Pan_by_StoveBurner", 600.0),
    ("make tomato pasta", "FloorPlan1+standins", "Heat_Pot_by_StoveBurner", 120.0),
]


@pytest.mark.parametrize(("goal", "scene", "task", "seconds"), PROCESSES, ids=[p[2] for p in PROCESSES])
def test_an_appliance_stays_on_for_its_process(exports, goal, scene, task, seconds):
    """Switched on in the task's attended part, off no earlier than the process is over."""
    data = exports[(goal, scene)]
    entry = next(e for e in plan(goal, resolve_scene(scene, goal=goal)).schedule.entries if e.task == task)
    actions = [s for s in data["steps"] if s["type"] == "action"]
    on = next(s for s in actions if s["task"] == task and s["step"]["action"] == "ToggleObjectOn")
    switch = on["step"]["objectId"]
    off = next(
        s
        for s in actions
        if s["t"] > on["t"]
        and (s["step"]["action"], s["step"].get("objectId")) == ("ToggleObjectOff", switch)
    )
    assert entry.start <= on["t"] < entry.end - seconds
    assert off["t"] - on["t"] >= seconds and off["t"] >= round(entry.end, 3)
    between = [s for s in actions if on["t"] <= s["t"] < off["t"] and s["step"].get("objectId") == switch]
    assert [s["step"]["action"] for s in between] == ["ToggleObjectOn"]
    if task.startswith("Heat_"):  # the heating task itself switches off, at its end
        assert off["task"] == task and off["t"] == round(entry.end, 3)


def test_an_agent_switching_off_mid_task_goes_back_before_its_next_interaction():
    bowl, knob = Goto("Bowl|1", 1.0, 1.0), Goto("StoveKnob|1", 3.0, 0.0)
    off = Act("ToggleObjectOff", "StoveKnob|1")
    items = [
        (10.0, 0, 0, "pickup_Bowl", bowl),
        (12.0, 0, 1, "Heat_Pot", knob),
        (12.0, 0, 2, "Heat_Pot", off),
        (12.0, 1, 3, "open_Fridge", Goto("Fridge|1", 0.0, 2.0)),
        (14.0, 0, 4, "pickup_Bowl", Act("PickupObject", "Bowl|1")),
    ]
    out = _back_in_place(items)
    assert out[:4] == items[:4]
    assert out[4:] == [(14.0, 0, 4, "pickup_Bowl", bowl), items[4]]
    moved_on = [*items[:3], (14.0, 0, 4, "pickup_Bowl", Goto("Plate|1", 2.0, 2.0))]
    assert _back_in_place(moved_on) == moved_on  # its next step goes somewhere anyway


def test_cli_stand_in_exports_replay_and_simulate_on_the_fake(run_cli, tmp_path):
    path = tmp_path / "cake.json"
    code, out, err = run_cli(
        "export", "bake a cake", "--standins", "--out", path, "--run", "--controller", "fake"
    )
    assert code == 0, err
    assert "[fake] all" in out and "goal holds" in out
    assert json.loads(path.read_text())["controller"]["scene"] == "FloorPlan1"
    code, out, err = run_cli("replay-thor", path, "--controller", "fake")
    assert code == 0 and "goal holds" in out, err
    code, out, err = run_cli("export", "make tomato pasta", "--scene", "FloorPlan5+standins", "--out", path)
    assert code == 0, err
    assert json.loads(path.read_text())["controller"]["scene"] == "FloorPlan5"
    code, out, err = run_cli(
        "simulate", "bake a cake", "--scene", "FloorPlan24+standins", "--thor", "fake", "--json"
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["success"] and data["execution_failures"] == [] and data["goal_met"]
