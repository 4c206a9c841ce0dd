"""`planner.needs_step`: a step every plan for a goal must have, proved without a planner
run (the call-off's check keeps the person's drawer this way); never claimed for a step a
plan the planner finds does without."""

import pytest

from heron.api import benchmark_scene
from heron.decompose import planner
from heron.decompose.recipes import RecipeDecomposer
from heron.world import World


@pytest.fixture(scope="module")
def kitchen():
    return benchmark_scene("salad")


def _goal(text, scene):
    return RecipeDecomposer().decompose(text, scene).goal


def test_the_knife_in_the_closed_drawer_needs_the_drawer_opened(kitchen):
    world = World.initial(kitchen)
    assert world.where["Knife"] == "Drawer" and "Drawer" not in world.opened
    goal = _goal("make a salad", kitchen)
    for step in ("open_Drawer", "pickup_Knife", "slice_Tomato", "put_Apple_in_Bowl"):
        assert planner.needs_step(goal, world, step), step
    for step in ("close_Drawer", "put_Knife_in_Bowl"):  # a plan can do without these
        assert not planner.needs_step(goal, world, step), step


def test_an_open_drawer_is_not_opened_again(kitchen):
    world = World.initial(kitchen)
    world.opened.add("Drawer")
    assert not planner.needs_step(_goal("make a salad", kitchen), world, "open_Drawer")


def test_a_salad_without_apple_needs_no_apple_step(kitchen):
    world = World.initial(kitchen)
    goal = _goal("make a salad without apple", kitchen)
    for step in ("pickup_Apple", "slice_Apple", "put_Apple_in_Bowl"):
        assert not planner.needs_step(goal, world, step), step
    assert planner.needs_step(goal, world, "slice_Lettuce")


@pytest.mark.parametrize("text", ["make a salad", "make a salad without apple", "make coffee", "make toast"])
def test_every_step_proved_needed_is_in_the_plan_found(kitchen, text):
    world = World.initial(kitchen)
    goal = _goal(text, kitchen)
    plan = {t.base_id for t in planner.plan_goal(goal, kitchen, world=world).tasks}
    conditions = (*goal.conditions, *planner.leave_as_found(goal.conditions, world))
    model = planner.relevant(conditions, world)
    planner._ground(model)  # noqa: SLF001  (every step the planner could use)
    steps = {task for task, _pre, _effects in model.actions.values()}
    needed = {s for s in steps if planner.needs_step(goal, world, s)}
    assert needed and needed <= plan and len(steps) > len(needed)
