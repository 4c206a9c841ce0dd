import pytest

from heron.errors import SceneError
from heron.scene import bundled_scene_names, load_scene


def test_all_thirty_kitchens_are_bundled_and_load():
    names = bundled_scene_names()
    assert names == [f"FloorPlan{i}" for i in range(1, 31)]
    for name in names:
        scene = load_scene(name)
        assert scene.name == name
        assert scene.reachable_positions, name
        assert scene.has_type("CounterTop"), name


def test_paper_ids_resolve_to_nearest_object_of_same_type(fp1):
    # The paper's FloorPlan1 ids (older AI2-THOR) differ from 5.x by a few centimetres.
    assert fp1.get("Fridge|-02.10|+00.00|+01.09").id == "Fridge|-02.10|+00.00|+01.07"
    assert fp1.get("Knife|-01.68|+00.79|-00.24").id == "Knife|-01.70|+00.79|-00.22"
    assert fp1.get("Lettuce|-01.81|+00.98|-00.94").id == "Lettuce|-01.81|+00.97|-00.94"
    assert fp1.get("Tomato").id == "Tomato|-00.39|+01.14|-00.81"


def test_id_too_far_lists_what_the_scene_has_of_that_type(fp1):
    with pytest.raises(SceneError) as err:
        fp1.get("Fridge|+01.00|+00.00|+01.09")
    assert "Fridge|-02.10|+00.00|+01.07" in str(err.value)
    assert "0.1 m" in str(err.value)


def test_unknown_type_lists_scene_types(fp1):
    with pytest.raises(SceneError) as err:
        fp1.get("Oven")
    msg = str(err.value)
    assert "unknown object 'Oven' in scene FloorPlan1" in msg
    assert "Microwave" in msg


def test_ambiguous_type_asks_for_an_id(fp1):
    with pytest.raises(SceneError, match="ambiguous"):
        fp1.get("StoveBurner")


def test_unknown_scene_and_scene_from_path(tmp_path):
    with pytest.raises(SceneError, match="unknown scene 'FloorPlan99'"):
        load_scene("FloorPlan99")
    path = tmp_path / "k.json"
    path.write_text(
        '{"scene": "Mine", "agent_start": {"x": 0, "z": 0}, '
        '"objects": [{"id": "CounterTop|+00.00|+00.90|+00.00", "type": "CounterTop", '
        '"position": {"x": 0, "y": 0.9, "z": 0}}]}'
    )
    assert load_scene(path).name == "Mine"
    bad = tmp_path / "bad.json"
    bad.write_text('{"scene": "Mine", "agent_start": {"x": 0, "z": 0}, "objects": [], "colour": 1}')
    with pytest.raises(SceneError, match="colour"):
        load_scene(bad)
