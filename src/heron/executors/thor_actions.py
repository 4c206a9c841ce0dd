"""From one HERON sub-task to AI2-THOR `controller.step` payloads (shared by export and executor).

A sub-task becomes *intents*: go next to an object, then interact with it by id.
`Standing` turns "go next to" into a `TeleportFull` to a reachable grid point within
`visibilityDistance` of where the object is at that moment, facing it, and not on the
point another agent stands on. Which ids and positions are current is the caller's
business: the exporter asks HERON's symbolic world, the executor asks the controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from heron.data_tables import data_table
from heron.errors import ExecutorError
from heron.estimate.navigation import NavGrid
from heron.scene import Scene
from heron.standins import base_scene_name
from heron.tasks import SubTask

VISIBILITY_DISTANCE = 1.5
HORIZON = 30.0
APPLIANCES = ("Microwave", "StoveBurner", "Toaster", "CoffeeMachine")
ACTION_OF = {
    "open": "OpenObject",
    "close": "CloseObject",
    "slice": "SliceObject",
    "toggle_on": "ToggleObjectOn",
    "toggle_off": "ToggleObjectOff",
}


@dataclass(frozen=True)
class Goto:
    """Stand next to `object_id`, which is at (x, z) now."""

    object_id: str
    x: float
    z: float


@dataclass(frozen=True)
class Act:
    """One interaction primitive on `object_id`."""

    action: str
    object_id: str
    force: bool = False


def intents(task: SubTask, obj: str, dest: str | None, switch: str | None, where) -> list[Goto | Act]:
    """The primitives of `task`: `obj` the id acted on, `dest` where a carried thing goes,
    `switch` what to toggle (a StoveKnob for a burner), `where(id)` -> (x, z) now."""

    def goto(object_id: str) -> Goto:
        x, z = where(object_id)
        return Goto(object_id, x, z)

    if task.verb in ("pickup", "put_in", "put_on"):
        if dest is None:
            raise ExecutorError(f"{task.id}: no receptacle to put the {task.obj} in or on")
        return [goto(obj), Act("PickupObject", obj), goto(dest), Act("PutObject", dest)]
    if task.verb in ("heat", "boil"):
        if switch is None:
            raise ExecutorError(
                f"{task.id}: the {task.obj} is not in or on an appliance to switch on "
                f"({', '.join(APPLIANCES)})"
            )
        return [goto(switch), Act("ToggleObjectOn", switch), Act("ToggleObjectOff", switch)]
    target = switch if task.verb in ("toggle_on", "toggle_off") and switch else obj
    return [goto(target), Act(ACTION_OF[task.verb], target)]


def knob_for(scene_name: str, burner: str) -> str | None:
    """The StoveKnob that switches `burner` (scene data `controls` of the AI2-THOR kitchen the
    scene comes from: `FloorPlan1` for `FloorPlan1:pasta` or `FloorPlan1+Flour=Bottle`), if any."""
    states = data_table("scene_states.json")["scenes"].get(base_scene_name(scene_name), {})
    controls = states.get("controls", {})
    return next((knob for knob, ids in sorted(controls.items()) if burner in ids), None)


def compatible(obj_type: str, receptacle_type: str) -> bool:
    """AI2-THOR's default object/receptacle pairing (object types table); else forceAction."""
    info = data_table("object_types.json")["types"].get(obj_type, {})
    return receptacle_type in info.get("compatible_receptacles", [])


def step_payload(act: Act, agent_index: int) -> dict:
    payload = {
        "action": act.action,
        "objectId": act.object_id,
        "forceAction": act.force,
        "agentId": agent_index,
    }
    if act.action == "OpenObject":
        payload["openness"] = 1.0
    return payload


class Standing:
    """Reachable grid points to stand on; poses facing a target, avoiding other agents."""

    def __init__(self, scene: Scene, reach: float = VISIBILITY_DISTANCE) -> None:
        self.points = [(float(x), float(z)) for x, z in NavGrid(scene).points]
        self.y = scene.agent_start.y
        self.start = (scene.agent_start.x, scene.agent_start.z)
        self.reach = reach

    def ranked(self, x: float, z: float) -> list[tuple[float, float, float]]:
        """(distance, px, pz) of every point, nearest first."""
        return sorted((math.hypot(px - x, pz - z), px, pz) for px, pz in self.points)

    def needed_reach(self, targets: list[tuple[float, float]]) -> float:
        """The visibilityDistance at which two agents can stand within reach of every target."""
        worst = max((self.ranked(x, z)[min(1, len(self.points) - 1)][0] for x, z in targets), default=0.0)
        return max(VISIBILITY_DISTANCE, math.ceil((worst + 0.05) * 20) / 20)

    def pose(self, goal: Goto, agent_index: int, occupied: list[tuple[float, float]]) -> dict:
        """A TeleportFull pose next to `goal`: this agent's preferred free point in reach."""
        free = [
            (d, px, pz)
            for d, px, pz in self.ranked(goal.x, goal.z)
            if d <= self.reach - 0.01 and all(math.hypot(px - ox, pz - oz) > 0.2 for ox, oz in occupied)
        ]
        if not free:
            raise ExecutorError(
                f"no free reachable point within {self.reach} m of {goal.object_id}; "
                "raise visibilityDistance or move the other agent"
            )
        _, px, pz = free[min(agent_index, len(free) - 1)]
        heading = math.degrees(math.atan2(goal.x - px, goal.z - pz)) % 360.0
        return self.teleport((px, pz), round(heading, 2), HORIZON)

    def teleport(self, point: tuple[float, float], heading: float, horizon: float) -> dict:
        return {
            "action": "TeleportFull",
            "position": {"x": point[0], "y": self.y, "z": point[1]},
            "rotation": {"x": 0.0, "y": heading, "z": 0.0},
            "horizon": horizon,
            "standing": True,
        }

    def starts(self, count: int) -> list[dict]:
        """Start poses: the `count` reachable points nearest the scene's agent start, facing +z."""
        return [self.teleport((px, pz), 0.0, 0.0) for _, px, pz in self.ranked(*self.start)[:count]]
