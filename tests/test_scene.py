import pytest

from heron.errors import SceneError
from heron.scene import bundled_scene_names, load_scene
from tests.conftest import EXAMPLES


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


def _fp1_data() -> dict:
    return load_scene("FloorPlan1").model_dump(mode="json", by_alias=True)


def test_a_parent_receptacle_that_is_no_object_is_refused():
    """The tomato's counter id with one digit off: refused, naming the tomato, the id and
    the real counter as the closest id (it was accepted, a container nobody could find)."""
    from heron.errors import SceneError
    from heron.scene import scene_from_data

    data = _fp1_data()
    for o in data["objects"]:
        if o["type"] == "Tomato":
            o["parent_receptacles"] = ["CounterTop|-00.08|+01.15|00.01"]
    with pytest.raises(SceneError) as err:
        scene_from_data(data, "mine.json")
    text = str(err.value)
    assert "invalid scene mine.json" in text
    tomato, wrong = "Tomato|-00.39|+01.14|-00.81", "CounterTop|-00.08|+01.15|00.01"
    assert f"object {tomato!r} lists parent_receptacles {wrong!r}, which is no object" in text
    assert "closest ids: CounterTop|-00.08|+01.15|00.00" in text


def test_an_object_type_ai2thor_lacks_is_kept_with_a_shown_warning(tmp_path, caplog):
    """"Letuce" is no AI2-THOR type: the scene loads (user scenes may bring new types) but a
    warning names it and suggests Lettuce; FloorPlan1 as shipped gets none."""
    import json
    import logging

    data = _fp1_data()
    for o in data["objects"]:
        if o["type"] == "Lettuce":
            o["type"] = "Letuce"
            o["id"] = "Letuce" + o["id"][len("Lettuce") :]
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(data))
    with caplog.at_level(logging.WARNING, logger="heron.scene"):
        scene = load_scene(path)
    assert "Letuce" in scene.types()
    warnings = [r.getMessage() for r in caplog.records]
    assert len(warnings) == 1, warnings
    head = f"scene {path}: object type 'Letuce' (Letuce|-01.81|+00.97|-00.94) is not an AI2-THOR type"
    assert head in warnings[0]
    assert "did you mean Lettuce or LettuceSliced?" in warnings[0]
    assert load_scene("FloorPlan1").unknown_types() == []


def test_plan_json_notes_name_an_unknown_object_type(run_cli, tmp_path):
    """A scene file with a 'Toastr' (a typo of Toaster): `heron plan --json` carries the
    warning in its notes (it was only logged), and stderr says it once, as a note."""
    import json

    data = _fp1_data()
    for o in data["objects"]:
        if o["type"] == "Toaster":
            o["type"] = "Toastr"
    path = tmp_path / "typo.json"
    path.write_text(json.dumps(data))
    for args in (["make a salad"], ["--graph", str(EXAMPLES / "salad_graph.json")]):
        code, out, err = run_cli("plan", *args, "--scene", path, "--json")
        assert code in (0, 3), err  # the paper's graph meets FloorPlan1's knife in a drawer: 3
        notes = [n for n in json.loads(out)["notes"] if "'Toastr'" in n]
        assert len(notes) == 1 and "is not an AI2-THOR type; did you mean Toaster or" in notes[0]
        assert err.count("'Toastr'") == 1 and "note: scene" in err
