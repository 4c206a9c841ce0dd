import math

import pytest

from heron.agents import BaseSpec
from heron.estimate.navigation import NavGrid, navigation_time, trapezoid_time
from tests.conftest import corridor_scene


def test_trapezoid_profile_by_hand():
    # v = 1.0 m/s, a = 0.5 m/s^2: cruising needs d >= v^2/a = 2 m.
    assert trapezoid_time(3.0, 1.0, 0.5) == pytest.approx(5.0)  # 2 s ramps + 1 m cruise... = v/a + d/v
    assert trapezoid_time(1.0, 1.0, 0.5) == pytest.approx(2 * math.sqrt(2))
    assert trapezoid_time(2.0, 1.0, 0.5) == pytest.approx(4.0)  # both formulas agree at the switch
    assert trapezoid_time(0.0, 1.0, 0.5) == 0.0


def test_navigation_adds_rotation_and_overhead():
    husky = BaseSpec()
    assert navigation_time(husky, 3.0, 90.0) == pytest.approx(5.0 + 0.75 + 1.0)
    assert navigation_time(husky, 0.0, 0.0) == 0.0


def test_straight_corridor_is_straight_and_a_bend_costs_a_turn():
    grid = NavGrid(corridor_scene(3.0))
    a, _ = grid.nearest(0.0, 0.0)
    b, _ = grid.nearest(3.0, 0.0)
    distance, rotation = grid.leg(a, b, None, None)
    assert distance == pytest.approx(3.0)
    assert rotation == pytest.approx(0.0)
    bent = NavGrid(corridor_scene(3.0, bend=True))
    a, _ = bent.nearest(0.0, 0.0)
    b, _ = bent.nearest(3.0, 3.0)
    distance, rotation = bent.leg(a, b, None, None)
    assert distance == pytest.approx(6.0)  # the inside corner is not reachable floor
    assert rotation == pytest.approx(90.0)


def test_facing_objects_adds_turns():
    grid = NavGrid(corridor_scene(3.0))
    a, _ = grid.nearest(0.0, 0.0)
    b, _ = grid.nearest(3.0, 0.0)
    # Start facing an object at -z (90 deg right of the path), end facing one at -z: 90 + 90.
    _, rotation = grid.leg(a, b, (0.0, -0.5), (3.0, -0.5))
    assert rotation == pytest.approx(180.0)


def test_disconnected_grid_keeps_the_agents_part(fp1):
    from heron.scene import load_scene

    grid = NavGrid(load_scene("FloorPlan29"))
    assert grid.disconnected
    assert not NavGrid(fp1).disconnected
