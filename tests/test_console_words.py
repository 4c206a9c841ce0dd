"""What the console says in words: a missing ingredient points at the console's own
choice (not a command line), and "What changed" only says what changed for the person."""

from __future__ import annotations

import asyncio
import time

import pytest

pytest.importorskip("fastapi")

from heron.api import decompose, resolve_scene
from heron.decompose.recipes import for_console
from heron.errors import HeronError
from heron.server.live import LiveSession, Rejected, describe_changes, make_session, new_session
from heron.server.store import EventStore

SPEC = {"goal": "make a salad", "scene": "FloorPlan1"}
CHOICE = 'choose the kitchen "FloorPlan1+standins"'


def test_a_dish_the_kitchen_lacks_ingredients_for_names_the_stand_in_kitchen_not_a_command():
    with pytest.raises(Rejected) as made:
        asyncio.run(make_session({"goal": "make tomato pasta", "scene": "FloorPlan1"}, None))
    said = str(made.value)
    assert made.value.status == 422 and "has no Pasta" in said and "Bread as Pasta" in said
    assert CHOICE in said and '"with stand-ins"' in said
    assert "heron plan" not in said and "--" not in said


def test_a_goal_change_the_kitchen_lacks_ingredients_for_says_the_same(tmp_path):
    store = EventStore(tmp_path / "w.db")
    store.create("s", SPEC, time.time())
    live = LiveSession("s", SPEC, time.time(), store, speed=1.0)
    try:
        with pytest.raises(Rejected) as said:
            asyncio.run(live.apply({"type": "utterance", "text": "also make tomato pasta"}))
        assert CHOICE in str(said.value) and "heron plan" not in str(said.value)
    finally:
        store.close()


def test_only_the_command_line_advice_is_reworded():
    with pytest.raises(HeronError) as cli:
        decompose("make tomato pasta", resolve_scene("FloorPlan1"))
    assert 'heron plan "make tomato pasta" --scene FloorPlan1 --standins' in str(cli.value)  # the CLI's
    assert for_console(str(cli.value)).endswith(
        CHOICE + ' (pick the dish where the Dish list offers it "with stand-ins": the session starts there)'
    )
    other = "scene FloorPlan1 has no Banana and no stand-in for it"
    assert for_console(other) == other


def test_a_re_plan_that_changes_nothing_for_the_person_is_not_reported():
    s = new_session(SPEC)
    assert describe_changes(s.schedule, s.schedule, "human", set()) == []
    mine = [e for e in s.schedule.entries if e.agent == "human"]
    moved = s.schedule.replace(
        entries=tuple(e.replace(agent="robot") if e is mine[-1] else e for e in s.schedule.entries)
    )
    assert describe_changes(s.schedule, moved, "human", set()) == [f"{mine[-1].task} moved to the robot"]


def test_what_changed_lists_only_re_plans_that_changed_something_for_the_person(tmp_path):
    from tests.live_console import salad_console

    live = salad_console(tmp_path, speed=1.0)
    s = live.session
    try:
        s.pending.append("performance")
        live._install(1, s.schedule)  # noqa: SLF001 (a re-plan that changes nothing)
        assert len(s.replans) == 2 and live.changes == []
        mine = [e for e in s.schedule.entries if e.agent == "human"]
        moved = s.schedule.replace(
            entries=tuple(e.replace(agent="robot") if e is mine[-1] else e for e in s.schedule.entries)
        )
        s.pending.append("performance")
        live._install(1, moved)  # noqa: SLF001
        assert [c["lines"] for c in live.changes] == [[f"{mine[-1].task} moved to the robot"]]
        assert live.state()["changes"] == live.changes
    finally:
        live.store.close()
