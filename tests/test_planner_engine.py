"""Fast Downward run in-process (translator here, search binary once) plans as its driver does."""

import pytest

from heron.api import resolve_scene
from heron.data_tables import data_table
from heron.decompose import fast_downward, planner
from heron.decompose.planner import PlanningError, plan_conditions
from heron.decompose.recipes import RecipeDecomposer
from heron.tasks import Condition
from heron.world import World

pytestmark = pytest.mark.skipif(
    not fast_downward.available(), reason="up-fast-downward's wheel layout differs"
)

CASES = [
    ("FloorPlan1", "salad"),
    ("FloorPlan7", "baking"),
    ("FloorPlan11", "chicken with grilled vegetables"),
    ("FloorPlan4", "tomato pasta"),
]


def _graphs(monkeypatch, in_process: bool):
    """Every case's graph and its goal change's graph, planned cold by one of the two routes."""
    planner.clear_caches()
    if not in_process:  # the reference: unified-planning's engine, which runs Fast Downward's driver
        monkeypatch.setattr(fast_downward, "available", lambda: False)
    changes = data_table("goal_changes.yaml")
    out = {}
    for kitchen, dish in CASES:
        d = RecipeDecomposer()
        scene = resolve_scene(f"{kitchen}+standins", goal=f"make {dish}")
        graph = out[kitchen, dish] = d.decompose(f"make {dish}", scene)
        out[kitchen, changes[dish]] = d.decompose(changes[dish], scene, current=graph.goal)
    monkeypatch.undo()
    planner.clear_caches()
    return out


def test_in_process_fast_downward_gives_the_drivers_plans(monkeypatch):
    fast, driver = _graphs(monkeypatch, True), _graphs(monkeypatch, False)
    assert fast.keys() == driver.keys() and len(fast) == 2 * len(CASES)
    for key, graph in fast.items():
        assert graph == driver[key], key
        assert graph.tasks, key


def test_the_translator_writes_nothing_to_the_callers_stdout(capfd, fp1):
    planner.clear_caches()
    RecipeDecomposer().decompose("make a salad", fp1)
    assert capfd.readouterr().out == ""


def test_an_unreachable_goal_is_a_planning_error_naming_it(fp1):
    world = World.initial(fp1)
    # Each condition alone can be reached, both together cannot: the search says so.
    both = (Condition.parse("Tomato in Bowl"), Condition.parse("Tomato in Fridge"))
    with pytest.raises(PlanningError, match=r"Tomato in Bowl, Tomato in Fridge.*fast-downward: unsolvable"):
        plan_conditions(both, world)
    # One no sub-task can bring about is named before any search, with the rule in the way.
    with pytest.raises(PlanningError, match=r"cannot reach 'Tomato in Toaster': a Toaster takes only Bread"):
        plan_conditions((Condition.parse("Tomato in Toaster"),), world)
    with pytest.raises(PlanningError, match=r"CoffeeMachine': a CoffeeMachine takes only Mug or Cup"):
        plan_conditions((Condition.parse("Apple in CoffeeMachine"),), world)


def test_bread_for_the_toaster_is_sliced_first(fp1):
    # A toaster takes only sliced bread, so the knife is part of the problem though the goal names none.
    from heron.decompose.planner import execute

    world = World.initial(fp1)
    graph = plan_conditions((Condition.parse("Bread in Toaster"),), world)
    assert {"pickup_Knife", "slice_Bread", "put_Bread_in_Toaster"} <= set(graph.ids())
    assert execute(graph, world).holds(Condition.parse("Bread in Toaster"))


KITCHENS = ("FloorPlan1", "FloorPlan7", "FloorPlan11", "FloorPlan19", "FloorPlan29")


def test_heron_writes_the_pddl_unified_planning_would_for_every_dish(monkeypatch, tmp_path):
    """Fast Downward gets the task as HERON's own PDDL (`strips`), not unified-planning's
    writer (whose import costs over a second). Checked against that writer: for every dish
    and its goal change in five kitchens, both texts translate to the same SAS task, so the
    search sees the same problem and finds the same plan."""
    from unified_planning.io import PDDLWriter

    from heron.decompose.recipes import recipes

    tasks = []
    solve = fast_downward.plan
    monkeypatch.setattr(fast_downward, "plan", lambda task: (tasks.append(task), solve(task))[1])
    planner.clear_caches()
    changes = data_table("goal_changes.yaml")
    for kitchen in KITCHENS:
        for dish in recipes():
            scene = resolve_scene(f"{kitchen}+standins", goal=f"make {dish}")
            graph = RecipeDecomposer().decompose(f"make {dish}", scene)
            if dish in changes:
                RecipeDecomposer().decompose(changes[dish], scene, current=graph.goal)
    planner.clear_caches()
    assert len(tasks) >= 2 * len(KITCHENS) * 4
    for i, task in enumerate(tasks):
        ours, theirs = [tmp_path / f"{i}-{who}" for who in ("ours", "up")]
        writer = PDDLWriter(planner.up_problem(task))
        for folder, domain, problem in (
            (ours, task.domain(), task.problem()),
            (theirs, writer.get_domain(), writer.get_problem()),
        ):
            folder.mkdir()
            (folder / "domain.pddl").write_text(domain)
            (folder / "problem.pddl").write_text(problem)
            fast_downward.translate(folder / "domain.pddl", folder / "problem.pddl", folder / "out.sas")
        assert (ours / "out.sas").read_text() == (theirs / "out.sas").read_text(), task.goal


def test_a_name_pddl_cannot_hold_is_an_error_not_a_renamed_fact():
    from heron.decompose import strips

    assert strips.pddl_name("f_", "at__Apple__Bowl") == "f_at_x_apple_x_bowl"
    with pytest.raises(PlanningError, match=r"cannot name 'at__Apple \(2\)' in PDDL"):
        strips.pddl_name("f_", "at__Apple (2)")
    with pytest.raises(PlanningError, match=r"'on__A' and 'on__a' are both 'f_on_x_a'"):
        strips.unique({"on__A": "f_on_x_a", "on__a": "f_on_x_a"})


def test_without_the_wheels_fast_downward_pyperplan_plans_the_same_task(monkeypatch, fp1):
    """The fallback engine gets the task through unified-planning (`planner.up_problem`)."""
    from heron.decompose.planner import execute

    planner.clear_caches()
    monkeypatch.setattr(fast_downward, "available", lambda: False)
    monkeypatch.setattr(planner, "_engine", lambda: "pyperplan")
    graph = RecipeDecomposer().decompose("make a salad", fp1)
    planner.clear_caches()
    assert {"slice_Tomato", "put_Tomato_in_Bowl", "put_Apple_in_Bowl"} <= set(graph.ids())
    world = execute(graph, World.initial(fp1))
    assert all(world.holds(c) for c in graph.goal.conditions)
