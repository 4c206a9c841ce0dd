"""The kitchen/dish pairs that failed when every embedded dish was planned, exported and replayed
on the fake controller in every kitchen (FloorPlan1-30, stand-ins where a dish lacks
ingredients): 268 of 270 replayed with the goal met; these two did not."""

import pytest

from heron.api import export_ai2thor, plan, replay_thor
from heron.errors import SceneError


def test_floorplan19_baking_opens_a_fridge_its_data_lists_inside_a_cabinet():
    """FloorPlan19's data lists its Fridge inside a Cabinet (overlapping boxes). HERON's world
    never encloses a fixed object and plans open_Fridge; the fake controller took the listing
    at its word and refused the fridge as hidden in the closed cabinet. It follows the
    world's rule now: the whole stream plays and the cake is made."""
    outcome = replay_thor(export_ai2thor("bake a cake", "FloorPlan19", standins=True), controller="fake")
    assert outcome.ok, outcome.summary()


def test_floorplan29_pasta_needs_two_cabinets_opened_and_says_so():
    """FloorPlan29's Pot is in Cabinet|-00.85|+00.59|-01.11 and its Bowl in
    Cabinet|+01.34|+00.59|-01.11, both closed. The world keeps one open state per type, so
    the plan opened one cabinet (the bowl's, nearer the work area) and the pot was picked
    from a closed cabinet. Not a plan that fails in the kitchen: an error naming both."""
    with pytest.raises(SceneError) as err:
        plan("make tomato pasta", "FloorPlan29", standins=True)
    assert str(err.value) == (
        "the Bowl and the Pot are in 2 different closed Cabinets (Cabinet|+01.34|+00.59|-01.11, "
        "Cabinet|-00.85|+00.59|-01.11) in scene FloorPlan29+Pasta=Bread; HERON keeps one state per "
        "Cabinet (one object per type) and would open only one: choose another kitchen"
    )
