""""A salad, then a coffee": the order said is precedence in the graph, a note says so, and the
embedded decomposer and the LLM path order alike; "and" leaves the order free."""

import json

import pytest

from heron.api import plan
from heron.decompose.goals import read_goal
from heron.decompose.llm import LLMDecomposer
from heron.decompose.recipes import RecipeDecomposer
from tests.fake_llm import FakeLLM, recorded

SALAD = [f"{x} {how}" for x in ("Lettuce", "Tomato", "Apple") for how in ("sliced", "in Bowl")]
COFFEE = ["Mug filled with Coffee"]
#: FloorPlan1's salad ends with its three puts in the bowl; the coffee starts with pickup_Mug.
ORDER_EDGES = {(f"put_{x}_in_Bowl", "pickup_Mug") for x in ("Tomato", "Lettuce", "Apple")}
COFFEE_STEPS = ("pickup_Mug", "put_Mug_in_CoffeeMachine", "toggle_on_CoffeeMachine")
COFFEE_STEPS += ("toggle_off_CoffeeMachine",)


@pytest.mark.parametrize(
    "utterance",
    [
        "make a salad, then a coffee",
        "make a salad and then a coffee",
        "a salad, after that a coffee",
        "a salad. afterwards a coffee",
    ],
)
def test_ordering_words_give_the_parts_in_order(utterance):
    goal = read_goal(utterance)
    parts = [(name, [str(c) for c in conds]) for name, conds in goal.order]
    assert parts == [("the salad", SALAD), ("the coffee", COFFEE)]


def test_and_leaves_the_order_free(fp1):
    assert read_goal("make a salad and a coffee").order == ()
    graph = RecipeDecomposer().decompose("make a salad and a coffee", fp1)
    assert not ORDER_EDGES & set(graph.deps)


def test_then_puts_every_coffee_step_after_the_salad(fp1):
    result = plan("make a salad, then a coffee", fp1)
    assert set(result.graph.deps) >= ORDER_EDGES
    entries = {e.task: e for e in result.schedule.entries}
    salad_end = max(e.end for t, e in entries.items() if t not in COFFEE_STEPS)
    assert all(entries[t].start >= salad_end - 1e-6 for t in COFFEE_STEPS)
    said = "in the order you said: every step of the coffee waits for the last steps of the salad"
    assert said in result.notes
    unordered = plan("make a salad and a coffee", fp1)
    assert not any("order you said" in n for n in unordered.notes)
    assert result.schedule.makespan > unordered.schedule.makespan  # the coffee no longer overlaps the salad


def test_the_llm_path_orders_as_the_embedded_decomposer(fp1, monkeypatch):
    """The model answers the salad and the coffee as one unordered graph (the embedded
    decomposer's graph for "a salad and a coffee"): HERON adds the order said, the same edges."""
    answer = recorded("salad_and_coffee_fp1.json")
    assert not ORDER_EDGES & {tuple(d) for d in json.loads(answer)["dependencies"]}
    with FakeLLM([{"content": answer}]) as server:
        monkeypatch.setenv("HERON_LLM_BASE_URL", server.url)
        llm = LLMDecomposer(model="m").decompose("make a salad, then a coffee", fp1)
    embedded = RecipeDecomposer().decompose("make a salad, then a coffee", fp1)
    assert set(llm.deps) == set(embedded.deps) and set(llm.deps) >= ORDER_EDGES
    assert llm.goal is not None and llm.goal.order == embedded.goal.order


def test_commands_keep_their_order_too(fp1):
    """The bread is sliced (open_Drawer, pickup_Knife, pickup_Bread, slice_Bread), then the
    apple goes in the fridge: both first steps of that part (open_Fridge, pickup_Apple)
    wait for slice_Bread, the bread's last step."""
    result = plan("slice the bread and then put the apple in the fridge", fp1)
    assert {("slice_Bread", "open_Fridge"), ("slice_Bread", "pickup_Apple")} <= set(result.graph.deps)
    said = "every step of 'Apple in Fridge' waits for the last steps of 'Bread sliced'"
    assert f"in the order you said: {said}" in result.notes


def test_and_then_in_a_change_of_mind_comes_after_what_is_wanted(fp1):
    """During a salad, "and then a coffee" adds the coffee after it: the same edges as
    "a salad, then a coffee"; "also a coffee" adds it with its order free."""
    salad = RecipeDecomposer().decompose("make a salad", fp1).goal
    then = RecipeDecomposer().decompose("and then a coffee", fp1, current=salad)
    assert [name for name, _ in then.goal.order] == ["the salad", "the coffee"]
    assert set(then.deps) >= ORDER_EDGES
    also = RecipeDecomposer().decompose("also a coffee", fp1, current=salad)
    assert also.goal.order == () and not ORDER_EDGES & set(also.deps)
