import math

import pytest

from heron.errors import GraphError, TaskError
from heron.tasks import SubTask, TaskGraph, critical_path

ALL_FORMS = [
    "pickup_Knife",
    "put_Tomato_on_CounterTop",
    "put_Tomato_in_Bowl",
    "open_Fridge",
    "close_Fridge",
    "slice_Apple",
    "Heat_Mug_by_Microwave",
    "Boil_Pasta_by_Pot",
    "toggle_on_CoffeeMachine",
    "toggle_off_StoveBurner",
    "open_Microwave_2",
    "pickup_Mug_1",
]


@pytest.mark.parametrize("name", ALL_FORMS)
def test_every_form_round_trips(name):
    assert SubTask.parse(name).id == name


def test_verbs_are_case_insensitive_and_normalised():
    assert SubTask.parse("Pickup_Lettuce").id == "pickup_Lettuce"
    assert SubTask.parse("heat_Mug_by_Microwave").id == "Heat_Mug_by_Microwave"
    t = SubTask.parse("put_Egg_in_Mug_3")
    assert (t.verb, t.obj, t.target, t.index) == ("put_in", "Egg", "Mug", 3)
    assert t.base_id == "put_Egg_in_Mug"


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("crack_Egg", "unknown verb 'crack'"),
        ("put_Tomato_Bowl", "put needs the form"),
        ("slice_tomato", "not an AI2-THOR object type"),
        ("pickup_Knife_Fork", "exactly one object"),
        ("Heat_Mug_in_Microwave", "heat needs the form"),
        ("put_Apple_in_Apple", "the Apple cannot be put in itself"),
        ("put_Plate_on_Plate_2", "the Plate cannot be put on itself"),
        ("Heat_Pot_by_Pot", "the Pot cannot be heated by itself"),
    ],
)
def test_bad_names_say_what_is_wrong(name, fragment):
    with pytest.raises(TaskError) as err:
        SubTask.parse(name)
    assert fragment in str(err.value)
    assert name in str(err.value)


def test_object_must_be_in_scene(fp1):
    with pytest.raises(TaskError, match="unknown object 'Oven' in scene FloorPlan1"):
        SubTask.parse("open_Oven").check_in_scene(fp1)


def test_graph_validation_errors():
    with pytest.raises(GraphError, match="appears twice"):
        TaskGraph.from_names(["pickup_Knife", "Pickup_Knife"], [])
    with pytest.raises(GraphError, match="unknown sub-task 'slice_Tomato'"):
        TaskGraph.from_names(["pickup_Knife"], [["pickup_Knife", "slice_Tomato"]])
    with pytest.raises(GraphError) as err:
        TaskGraph.from_names(
            ["pickup_Knife", "pickup_Tomato", "slice_Tomato"],
            [
                ["pickup_Knife", "pickup_Tomato"],
                ["pickup_Tomato", "slice_Tomato"],
                ["slice_Tomato", "pickup_Knife"],
            ],
        )
    assert "cycle" in str(err.value)
    assert all(t in str(err.value) for t in ("pickup_Knife", "pickup_Tomato", "slice_Tomato"))
    with pytest.raises(GraphError, match="unknown key 'extra'"):
        TaskGraph.from_paper_json({"tasks": ["pickup_Knife"], "dependencies": [], "extra": 1})


def test_transitive_reduction_drops_only_implied_edges():
    g = TaskGraph.from_names(
        ["pickup_Knife", "pickup_Tomato", "slice_Tomato", "put_Tomato_in_Bowl"],
        [
            ["pickup_Tomato", "slice_Tomato"],
            ["slice_Tomato", "put_Tomato_in_Bowl"],
            ["pickup_Tomato", "put_Tomato_in_Bowl"],
            ["pickup_Knife", "slice_Tomato"],
        ],
    )
    assert set(g.reduced().deps) == {
        ("pickup_Tomato", "slice_Tomato"),
        ("slice_Tomato", "put_Tomato_in_Bowl"),
        ("pickup_Knife", "slice_Tomato"),
    }


def test_critical_path_by_hand():
    # a(2) -> c(5) -> d(1); b(4) -> c. Longest: b, c, d = 10.
    length, path = critical_path(
        ["a", "b", "c", "d"], [("a", "c"), ("b", "c"), ("c", "d")], {"a": 2, "b": 4, "c": 5, "d": 1}
    )
    assert math.isclose(length, 10.0)
    assert path == ["b", "c", "d"]


def test_a_lower_case_object_suggests_the_type_it_means():
    with pytest.raises(TaskError, match=r"did you mean 'put_Tomato_in_Bowl'\?"):
        SubTask.parse("put_tomato_in_bowl")
    with pytest.raises(TaskError) as err:
        SubTask.parse("pickup_spork")
    assert "did you mean" not in str(err.value)
