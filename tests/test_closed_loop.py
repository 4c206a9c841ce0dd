"""The closed loop: world rules, Algorithm 1, verifier triggers, determinism, replay."""

import json

import numpy as np
import pytest

from heron.api import benchmark_scene, benchmark_task, replay, simulate
from heron.decompose.recipes import RecipeDecomposer
from heron.human import HUMAN_MODELS, HumanModel, simulate_human
from heron.session import Session, SessionConfig
from heron.simulate import simulate as run_trial
from heron.tasks import SubTask
from heron.world import StepFailed, StepImpossible, World

TASKS = ["salad", "baking", "chicken", "pasta"]
MODES = ["none", "pause", "goal_change"]


def graph_for(task):
    scene = benchmark_scene(task)
    return RecipeDecomposer().decompose(benchmark_task(task)["goal"], scene), scene


def test_world_preconditions_name_the_reason(fp1):
    w = World.initial(fp1)
    with pytest.raises(StepFailed, match="slice_Tomato: the Tomato has not been fetched"):
        w.check(SubTask.parse("slice_Tomato"))
    w.finish(SubTask.parse("pickup_Tomato"))
    with pytest.raises(StepFailed, match="slice_Tomato: no knife has been fetched"):
        w.check(SubTask.parse("slice_Tomato"))
    with pytest.raises(StepFailed, match="inside the closed Drawer"):
        w.check(SubTask.parse("pickup_Knife"))
    w.finish(SubTask.parse("open_Drawer"))
    w.finish(SubTask.parse("pickup_Knife"))
    w.check(SubTask.parse("slice_Tomato"))
    with pytest.raises(StepFailed, match="the Microwave is closed"):
        w.finish(SubTask.parse("pickup_Mug"))
        w.check(SubTask.parse("put_Mug_in_Microwave"))
    w.finish(SubTask.parse("open_Microwave"))
    w.finish(SubTask.parse("put_Mug_in_Microwave"))
    with pytest.raises(StepFailed, match="close the Microwave before heating"):
        w.check(SubTask.parse("Heat_Mug_by_Microwave"))


def test_a_step_no_state_allows_is_refused_as_such(fp1):
    # AI2-THOR cannot switch a Fridge on, nor open a Tomato: in no state of the kitchen.
    w = World.initial(fp1)
    for name, fragment in (
        ("toggle_on_Fridge", "a Fridge cannot be switched on or off"),
        ("toggle_off_Fridge", "a Fridge cannot be switched on or off"),
        ("open_Tomato", "a Tomato cannot be opened or closed"),
    ):
        with pytest.raises(StepImpossible, match=f"{name}: {fragment}"):
            w.check(SubTask.parse(name))
    w.check(SubTask.parse("toggle_on_Toaster"))  # a Toaster can
    with pytest.raises(StepFailed) as err:
        w.check(SubTask.parse("slice_Tomato"))
    assert not isinstance(err.value, StepImpossible)  # fetching the tomato first would do


def test_algorithm1_draws_by_hand():
    # calibration: durations as planned; mode none: no pause, no goal change.
    ev = simulate_human(
        [("a", 0.0, 5.0), ("b", 5.0, 9.0)], np.random.default_rng(0), "none", calibration=True
    )
    ends = [e["time"] for e in ev if e["type"] == "human_task_actual_end"]
    assert ends == [5.0, 9.0]
    # kappa is one truncated-normal draw inside [0.7, 1.3], applied to every task.
    model = HumanModel(rng=np.random.default_rng(5))
    assert 0.7 <= model.kappa <= 1.3
    assert model.next_task(10.0).base_duration == pytest.approx(10 * model.kappa)
    assert model.next_task(4.0).base_duration == pytest.approx(4 * model.kappa)
    # goal change: exactly once, after the first human task (q_goal = 1).
    ev = simulate_human([("a", 0, 1), ("b", 1, 2), ("c", 2, 3)], np.random.default_rng(1), "goal_change")
    changes = [e for e in ev if e["type"] == "human_interrupt_goal_change"]
    assert [c["task"] for c in changes] == ["a"]
    # pause: at most one, 5-15 s long, 30-70 % into its task.
    for seed in range(30):
        ev = simulate_human(
            [(f"t{i}", i * 10.0, i * 10.0 + 10) for i in range(6)], np.random.default_rng(seed), "pause"
        )
        pauses = [e for e in ev if e["type"] == "human_interrupt_pause"]
        assert len(pauses) <= 1
        for p in pauses:
            start = next(
                e["time"] for e in ev if e["type"] == "human_task_actual_start" and e["task"] == p["task"]
            )
            assert 5 <= p["duration"] <= 15
            assert 0.3 * 0.7 * 10 <= p["time"] - start <= 0.7 * 1.3 * 10


@pytest.mark.parametrize("mode", MODES)
def test_same_seed_same_trace(mode):
    graph, scene = graph_for("salad")
    a = run_trial(graph, scene, seed=11, mode=mode, config=SessionConfig(time_limit=1.0))
    b = run_trial(graph, scene, seed=11, mode=mode, config=SessionConfig(time_limit=1.0))
    # The proof label of the very first CP-SAT solve in a process can differ (FEASIBLE vs
    # OPTIMAL, same schedule): compare everything but the wall time and that label.
    strip = lambda evs: [e.model_dump(exclude={"solve_seconds", "status"}) for e in evs]  # noqa: E731
    assert strip(a.session.events) == strip(b.session.events)
    assert a.results() == b.results()
    c = run_trial(graph, scene, seed=12, mode=mode, config=SessionConfig(time_limit=1.0))
    assert c.kappa != a.kappa


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("mode", MODES)
def test_every_trial_ends_valid_and_meets_the_final_goal(task, mode):
    """Six seeds per cell (was twenty): each cell still sees its mode's event happen, which
    the last assertion checks, so the grid covers every (task, mode) at a third of the cost."""
    graph, scene = graph_for(task)
    seeds = range(6)
    triggered = 0
    for seed in seeds:
        trial = run_trial(graph, scene, seed=seed, mode=mode, config=SessionConfig(time_limit=0.5))
        s, r = trial.session, trial.results()
        assert r["failures"] == [] and r["violations"] == [], (seed, r)
        for ex in s.done.values():  # no task started before its predecessors were done
            for a, b in s.graph.deps:
                if b == ex.task and a in s.done:
                    assert s.done[a].end <= ex.start + 1e-9
        assert r["goal_met"] and r["success"], (seed, r["unmet_conditions"])
        if mode == "goal_change":
            assert any("goal_change" in rp.trigger.split("+") for rp in s.replans)  # one re-plan an instant
            if task == "salad":
                assert s.world.where.get("Apple") != "Bowl"
                assert not any(t.startswith("put_Apple") for t in s.graph.ids())
        triggered += any(mode in rp.trigger.split("+") for rp in s.replans)
    assert mode == "none" or triggered >= 2, f"only {triggered} of {len(seeds)} trials saw a {mode}"


def _slow_team():
    from heron.agents import default_team

    return default_team()


def test_slow_human_triggers_xi1_and_beats_the_stale_schedule():
    graph, scene = graph_for("salad")

    class Slow(HumanModel):
        def __post_init__(self):
            super().__post_init__()
            self.kappa = 1.3

    HUMAN_MODELS.register("slow", Slow)  # injected by name, as a plug-in would be
    try:
        slow = {"seed": 0, "mode": "none", "human_model": "slow"}
        adaptive = run_trial(graph, scene, **slow, config=SessionConfig(time_limit=1.0))
        stale = run_trial(graph, scene, **slow, config=SessionConfig(time_limit=1.0, replan_on=()))
    finally:
        HUMAN_MODELS.unregister("slow")
    assert adaptive.kappa == stale.kappa == {"human": 1.3}
    assert any(rp.trigger == "performance" for rp in adaptive.session.replans)
    assert stale.session.replans[-1].trigger == "initial"
    assert adaptive.results()["success"] and stale.results()["success"]
    assert adaptive.results()["final_makespan"] <= stale.results()["final_makespan"] + 1e-6


def test_pause_makes_the_human_unavailable_and_rearranges_the_robot():
    graph, scene = graph_for("salad")
    session = Session(scene=scene, team=_slow_team(), graph=graph, config=SessionConfig(time_limit=1.0))
    first = session.schedule
    human_first = next(e for e in sorted(first.entries, key=lambda e: e.start) if e.agent == "human")
    session.start(human_first.task, "human", human_first.start)
    session.pause("human", human_first.start + 1.0, 30.0)
    after = session.schedule
    assert session.replans[-1].trigger == "pause"
    kept = after.entry(human_first.task)
    assert kept.agent == "human" and kept.end >= human_first.start + 1.0 + 30.0 - 1e-3
    # Nothing else of the human's starts before the pause is over.
    assert all(
        e.start >= human_first.start + 31.0 - 1e-3
        for e in after.entries
        if e.agent == "human" and e.task != human_first.task
    )
    robot_before = [e.task for e in sorted(first.entries, key=lambda e: e.start) if e.agent == "robot"]
    robot_after = [e.task for e in sorted(after.entries, key=lambda e: e.start) if e.agent == "robot"]
    assert robot_before != robot_after  # the robot takes over work around the pause


def test_replay_reproduces_the_run(tmp_path):
    log = tmp_path / "run.jsonl"
    trial = simulate("make a salad", seed=3, mode="goal_change", log=log)
    session, header, logged = replay(log)
    assert session.results() == trial.results()
    assert {k: logged[k] for k in trial.results()} == json.loads(json.dumps(trial.results()))
    assert header["mode"] == "goal_change"


def test_cli_simulate_json_fields_and_replay(run_cli, tmp_path):
    log = tmp_path / "s.jsonl"
    code, out, err = run_cli(
        "simulate",
        "make a salad",
        "--seed",
        "2",
        "--mode",
        "pause",
        "--json",
        "--log",
        log,
        "--gantt",
        tmp_path / "g.png",
    )
    assert code == 0, err
    data = json.loads(out)
    assert {
        "success",
        "final_makespan",
        "replanning_count",
        "transport_rate",
        "balance",
        "total_steps",
        "final_tasks",
        "executed",
        "replans",
    } <= set(data)
    assert all({"time", "trigger", "count"} <= set(r) for r in data["replans"])
    code, out, err = run_cli("replay", log)
    assert code == 0 and "replay matches the log" in err
    assert "STARTING NEW EXPERIMENT" in out and "FINAL RESULTS" in out
    code, out, err = run_cli("simulate", "make a salad", "--mode", "panic")
    assert code == 2 and "unknown mode" in err


def test_export_ai2thor_payloads(run_cli):
    code, out, _ = run_cli("export", "make a salad", "--format", "ai2thor")
    assert code == 0
    data = json.loads(out)
    actions = {s["step"]["action"] for s in data["steps"] if s["type"] == "action"}
    assert {"TeleportFull", "PickupObject", "PutObject", "SliceObject", "OpenObject"} <= actions
    ids = {s["step"].get("objectId") for s in data["steps"] if s["type"] == "action"} - {None}
    from heron.scene import load_scene

    scene = load_scene("FloorPlan1")
    known = {o.id for o in scene.objects}
    assert all(i in known or i.split("|")[-1].split("_")[0].endswith("Sliced") for i in ids)


def test_two_humans_two_robots_each_human_with_their_own_draw(tmp_path):
    import yaml

    from heron.agents import load_team

    team_file = tmp_path / "team.yaml"
    team_file.write_text(
        yaml.safe_dump(
            {
                "agents": [
                    {"id": "ann", "kind": "human"},
                    {"id": "bob", "kind": "human", "hand_times": {"cut": 20}},
                    {"id": "r1", "kind": "robot", "arm": {}},
                    {"id": "r2", "kind": "robot", "arm": {"max_reach": 1.0}},
                ]
            }
        )
    )
    team = load_team(team_file)
    graph, scene = graph_for("salad")
    trial = run_trial(graph, scene, team=team, seed=4, mode="pause", config=SessionConfig(time_limit=0.5))
    assert trial.results()["success"]
    assert set(trial.kappa) == {"ann", "bob"} and trial.kappa["ann"] != trial.kappa["bob"]
    assert len({e.agent for e in trial.session.done.values()}) >= 3  # the work is shared out


@pytest.mark.parametrize(
    ("running", "needs_it"),
    [
        (["open_Drawer", "pickup_Knife"], ["slice_Tomato", "slice_Lettuce"]),  # the knife in hand
        (["open_Drawer"], ["pickup_Knife"]),  # the drawer the knife is in, being opened
    ],
)
def test_a_goal_change_keeps_new_steps_waiting_for_what_a_running_step_brings(running, needs_it):
    """Salad -> 'with tomato not apple' while a person still fetches the knife (or opens its
    drawer): the re-planned slices (the pickup) wait for that step, though they touch
    other objects. Two people on 2h2r failed 'no knife has been fetched' here."""
    graph, scene = graph_for("salad")
    s = Session(scene=scene, team=_slow_team(), graph=graph, config=SessionConfig(time_limit=0.5))
    t = 0.0
    for task in running:
        assert s.start(task, "human", t)
        if task != running[-1]:
            t += 5.0
            s.finish("human", t)
    s.utterance("to make salad with tomato not apple", t + 1.0)
    for task in needs_it:
        assert (running[-1], task) in s.graph.deps, (task, s.graph.deps)
        entry = next(e for e in s.schedule.entries if e.task == task)
        running_end = next(e.end for e in s.schedule.entries if e.task == running[-1])
        assert entry.start >= running_end - 1e-9


def test_a_goal_change_plans_no_detour():
    """Pasta -> 'also add a potato' after the pasta is fetched: the re-plan puts it in the
    pot; Fast Downward's satisficing plan first put it in the bowl and fetched it again
    (two needless steps before the 122 s boil, 38 s more on a 2h2r trial)."""
    graph, scene = graph_for("pasta")
    s = Session(scene=scene, team=_slow_team(), graph=graph, config=SessionConfig(time_limit=0.5))
    assert s.start("pickup_Pasta_1", "human", 3.0)
    s.finish("human", 12.0)
    s.utterance("make the pasta and also add a potato", 12.0)
    left = [t.id for t in s.graph.tasks if t.id not in s.done]
    pasta = [t for t in left if "Pasta" in t]
    assert pasta == ["put_Pasta_in_Pot", "pickup_Pasta_2", "put_Pasta_in_Bowl"], left
    assert {"pickup_Potato", "slice_Potato", "put_Potato_in_Bowl"} <= set(left)


def test_an_agent_on_its_way_is_planned_from_where_it_is_going():
    graph, scene = graph_for("salad")
    session = Session(scene=scene, team=_slow_team(), graph=graph, config=SessionConfig(time_limit=1.0))
    robot_task = next(
        e.task for e in sorted(session.schedule.entries, key=lambda e: e.start) if e.agent == "robot"
    )
    goal = session.problem.task(robot_task).start_location
    session.depart("robot", robot_task, 1.0, 6.5)
    session.advance(2.0)
    problem = session.current_problem()
    assert problem.available_from["robot"] == 7.5  # departed at 1 s, 6.5 s on the way
    assert problem.travel["robot"].time(None, goal) == 0.0  # it will be there
    assert session.events[-1].type == "agent_departed"
    session.start(robot_task, "robot", 7.5, travel=6.5)
    assert "robot" not in session.current_problem().available_from  # it has arrived and works


def test_mode_goal_change_changes_every_dish_or_says_it_cannot():
    """Each dish the simulated person can change their mind about gets a real change (coffee:
    'also make toast', so the bread ends toasted on a plate); a goal with no line in
    goal_changes.yaml is an error before any trial runs, not a trial with no change; an
    LLM's graph, named by the whole utterance, finds its dish's line."""
    from heron.errors import SimulationError
    from heron.simulate import goal_change_for
    from heron.tasks import GoalSpec

    trial = simulate("make coffee", "FloorPlan1", seed=0, mode="goal_change", time_limit=0.5)
    res = trial.session.results()
    assert res["goal_changed"] and res["success"]
    assert {"slice_Bread", "toggle_on_Toaster", "put_Bread_on_Plate"} <= set(trial.session.done)
    for goal in ("fry an egg", "make coffee and toast"):
        with pytest.raises(SimulationError, match=r"no goal change is known for .*goal_changes.yaml"):
            simulate(goal, "FloorPlan1", seed=0, mode="goal_change", time_limit=0.5)
    llm_named = GoalSpec(dish="to make a salad", utterance="to make a salad")
    assert goal_change_for(llm_named) == "to make salad with tomato not apple"


def test_a_goal_change_line_that_changes_nothing_is_an_error(monkeypatch):
    """'make a cup of coffee' for a coffee (the line the table had) leaves the goal as it is."""
    import heron.simulate
    from heron.errors import SimulationError

    monkeypatch.setattr(heron.simulate, "goal_change_utterance", lambda _dish: "make a cup of coffee")
    with pytest.raises(SimulationError, match=r"'make a cup of coffee' .* leaves 'coffee' as it is"):
        simulate("make coffee", "FloorPlan1", seed=0, mode="goal_change", time_limit=0.5)


def test_the_results_say_the_goal_changed_and_what_it_is_now_when_a_re_plan_serves_several_triggers():
    """A driver that solves elsewhere (the console) installs one re-plan for what came in
    meanwhile ('performance+goal_change'): the goal change is still one."""
    from heron.agents import default_team
    from heron.session import solve_for

    scene = benchmark_scene("salad")
    graph = RecipeDecomposer().decompose("make a salad", scene)
    s = Session(scene=scene, team=default_team(), graph=graph, config=SessionConfig(time_limit=0.5))
    assert s.results()["goal"] == s.results()["first_goal"] == "make a salad"
    s.deferred = True
    s.pending.append("performance")
    s.utterance("no apple", 1.0)
    s.utterance("also make coffee", 2.0)
    assert s.pending == ["performance", "goal_change", "goal_change"]
    s.install("+".join(dict.fromkeys(s.pending)), solve_for(s.config, *s.plan_request()))
    res = s.results()
    assert [r.trigger for r in s.replans] == ["initial", "performance+goal_change"]
    assert res["goal_changed"] and res["first_goal"] == "make a salad"
    assert res["goal"] == "make salad and coffee with lettuce, tomato, without apple"
