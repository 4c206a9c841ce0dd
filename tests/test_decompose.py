"""The embedded decomposer against hand-written expected graphs (the paper's four goals)."""

import contextlib
import json

import networkx as nx
import pytest

from heron.api import benchmark_scene, benchmark_task
from heron.decompose.planner import execute
from heron.decompose.recipes import DecompositionError, RecipeDecomposer, recipes
from heron.scene import load_scene
from heron.tasks import TaskGraph
from heron.world import StepFailed, World
from tests.conftest import ROOT

# The paper's graphs with the minimal dependencies each step needs, written by hand
# from the paper's logs (benchmarks/data/paper_graphs.json).
PAPER = json.loads((ROOT / "benchmarks" / "data" / "paper_graphs.json").read_text())


def expected(name: str, extra_tasks=(), extra_deps=()):
    g = PAPER[name]
    tasks = {t for t in g["durations"]} | set(extra_tasks)
    deps = {tuple(d) for d in g["deps"]} | set(extra_deps)
    return tasks, deps


def test_the_papers_salad_gives_the_appendix_d3_graph():
    # On FloorPlan1 the knife lies in a drawer, so the salad opens it first.
    graph = RecipeDecomposer().decompose(benchmark_task("salad")["goal"], benchmark_scene("salad"))
    tasks, deps = expected("salad", ["open_Drawer"], [("open_Drawer", "pickup_Knife")])
    assert set(graph.ids()) == tasks
    assert set(graph.deps) == deps
    assert graph.reduced().deps == graph.deps


def test_the_papers_chicken_cooks_in_the_pot_and_the_pan_at_once():
    # Each heating step cooks what is in its own vessel; the two burners work in
    # parallel, as in the paper's graph, also after the goal change (which re-plans
    # the pan before the pot in the planner's sequential order).
    d = RecipeDecomposer()
    graph = d.decompose(benchmark_task("chicken")["goal"], benchmark_scene("chicken"))
    tasks, deps = expected("chicken")
    assert set(graph.ids()) == tasks and set(graph.deps) == deps
    change = "cook chicken with grilled potato only"
    potato = d.decompose(change, benchmark_scene("chicken"), current=graph.goal)
    g = nx.DiGraph(potato.deps)
    pot, pan = "Heat_Pot_by_StoveBurner", "Heat_Pan_by_StoveBurner"
    assert not nx.has_path(g, pot, pan) and not nx.has_path(g, pan, pot)
    # What a heating step cooks must be in its vessel first (its condition is still read).
    assert nx.has_path(g, "put_Chicken_in_Pot", pot) and nx.has_path(g, "put_Potato_in_Pan", pan)


@pytest.mark.parametrize("task", ["salad", "baking", "chicken", "pasta"])
def test_paper_goals_execute_in_the_world_and_meet_their_conditions(task):
    scene = benchmark_scene(task)
    graph = RecipeDecomposer().decompose(benchmark_task(task)["goal"], scene)
    end = execute(graph, World.initial(scene))
    assert end.unmet(graph.goal) == []
    # Every step is needed: without any one of them the goal is not met or a step fails.
    # (Pickups aside: the planner puts things only from the work area and fills a vessel
    # only there, which the world does not insist on.)
    for drop in graph.ids():
        if graph.get(drop).verb == "pickup":
            continue
        smaller = TaskGraph(
            tasks=tuple(t for t in graph.tasks if t.id != drop),
            deps=tuple(d for d in graph.deps if drop not in d),
        )
        with contextlib.suppress(StepFailed):
            assert execute(smaller, World.initial(scene)).unmet(graph.goal), drop


def test_modifications_change_the_graph(fp1):
    d = RecipeDecomposer()
    no_apple = d.decompose("make a salad with tomato not apple", fp1)
    assert not any("Apple" in t for t in no_apple.ids())
    assert "put_Tomato_in_Bowl" in no_apple.ids()
    assert any(str(c) == "Apple not in Bowl" for c in no_apple.goal.conditions)
    egg = d.decompose("also add an egg", fp1, current=no_apple.goal)
    # The egg is in FloorPlan1's fridge: open it, take the egg, close it again.
    assert {"open_Fridge", "pickup_Egg", "close_Fridge", "slice_Egg", "put_Egg_in_Bowl"} <= set(egg.ids())
    assert ("open_Fridge", "pickup_Egg") in egg.deps and ("pickup_Egg", "close_Fridge") in egg.deps
    assert not any("Apple" in t for t in egg.ids())
    potato = d.decompose("cook chicken with grilled potato only", benchmark_scene("chicken"))
    assert "slice_Tomato" not in potato.ids() and "put_Potato_in_Pan" in potato.ids()


def test_repeated_actions_are_numbered():
    g = RecipeDecomposer().decompose("bake a bread", benchmark_scene("baking"))
    assert {"pickup_Mug_1", "pickup_Mug_2", "open_Microwave_1", "open_Microwave_2"} <= set(g.ids())
    assert ("Heat_Mug_by_Microwave", "open_Microwave_2") in g.deps


@pytest.mark.parametrize(
    "utterance",
    [
        "make a cup of coffee",
        "make toast",
        "make a sandwich",
        "make a fruit bowl",
        "make a salad",
        "make tomato pasta",
    ],
)
def test_every_recipe_plans_on_some_bundled_scene(utterance):
    from heron.api import plan_graph
    from heron.schedule.common import lower_bound

    scene = benchmark_scene("pasta") if "pasta" in utterance else load_scene("FloorPlan1")
    graph = RecipeDecomposer().decompose(utterance, scene)
    plan = plan_graph(graph, scene)  # validated by plan_graph; OPTIMAL must sit on the lower bound
    assert plan.schedule.status == "OPTIMAL"
    assert plan.schedule.makespan >= lower_bound(plan.problem, lp=False) - 1e-6


def test_unknown_dish_and_missing_ingredient_say_what_to_do(fp1):
    with pytest.raises(DecompositionError) as err:
        RecipeDecomposer().decompose("make sushi", fp1)
    assert "did not understand 'sushi'" in str(err.value) and "salad" in str(err.value)
    no_lettuce = fp1.replace(objects=tuple(o for o in fp1.objects if o.type != "Lettuce"))
    with pytest.raises(DecompositionError) as err:
        RecipeDecomposer().decompose("make a salad", no_lettuce)
    assert "has no Lettuce" in str(err.value) and "without lettuce" in str(err.value)
    with pytest.raises(DecompositionError, match="has no Pasta"):
        RecipeDecomposer().decompose("make tomato pasta", fp1)
    with pytest.raises(DecompositionError, match="has no Cucumber"):
        RecipeDecomposer().decompose("salad and add cucumber", fp1)
    with pytest.raises(DecompositionError, match="has no place for Pasta"):
        RecipeDecomposer().decompose("salad with pasta", fp1)


def test_recipes_are_all_loadable_and_cover_the_issue_list():
    assert {
        "salad",
        "baking",
        "chicken with grilled vegetables",
        "tomato pasta",
        "coffee",
        "toast",
        "sandwich",
        "fruit bowl",
        "breakfast",
    } <= set(recipes())


def test_cli_scene_path_without_lettuce_says_lettuce_is_missing(run_cli, tmp_path, fp1):
    kitchen = tmp_path / "my_kitchen.json"
    data = fp1.model_dump(mode="json", by_alias=True)
    data["objects"] = [o for o in data["objects"] if o["type"] != "Lettuce"]
    kitchen.write_text(json.dumps(data))
    code, out, err = run_cli("plan", "make a salad", "--scene", kitchen)
    assert code == 2 and "has no Lettuce" in err and len(err.strip().splitlines()) == 1
    code, out, err = run_cli("plan", "make a salad with tomato not apple", "--json")
    assert code == 0 and not any("Apple" in t for t in json.loads(out)["tasks"])


def test_a_fridge_listed_inside_a_cabinet_is_not_enclosed():
    # FloorPlan19's scene data puts the Fridge inside a Cabinet; fixed objects are never
    # enclosed (the containment rule in world.py), so only the fridge is opened for the egg.
    scene = load_scene("FloorPlan19")
    fridge = scene.of_type("Fridge")[0]
    assert any(p.startswith("Cabinet") for p in fridge.parent_receptacles)
    graph = RecipeDecomposer().decompose("make a salad with egg", scene)
    assert ("open_Fridge", "pickup_Egg") in graph.deps
    assert execute(graph, World.initial(scene)).unmet(graph.goal) == []


def test_a_goal_that_slices_in_a_kitchen_without_a_knife_says_so(fp1):
    """Not the planner's bare 'cannot reach Lettuce sliced': the missing knife is named."""
    from heron.api import plan
    from heron.scene import Scene

    data = fp1.model_dump(mode="json", by_alias=True)
    kept = [o for o in data["objects"] if o["type"] != "Knife"]
    knifeless = Scene.model_validate({**data, "objects": kept})
    with pytest.raises(DecompositionError, match=r"scene FloorPlan1 has no Knife .*slicing needs a Knife"):
        plan("make a salad", knifeless, time_limit=2.0)
