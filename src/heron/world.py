"""The symbolic kitchen: object states on AI2-THOR semantics, preconditions and effects.

State per object type of the task graph: where it is (a receptacle type, or the
work area once fetched), and whether it is open, sliced, on (toggled) or cooked.
Each sub-task checks its preconditions and applies its effects; a violated
precondition is a failed step with a reason. Each sub-task also expands into
AI2-THOR primitives (for Total Steps).

The world also tracks, per type, the AI2-THOR object id acting for it (`ids`) and the
id of the receptacle holding it (`holder`), step by step: slicing replaces the id by
the first piece AI2-THOR spawns (`<id>|<Type>Sliced_0`, or `EggCracked_0` for an egg),
so `heron export --format ai2thor` names every object as it is at that moment.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from heron.data_tables import data_table
from heron.grounding import WORK_AREA_TYPE, choose_instance, work_area_object
from heron.scene import Scene, SceneObject
from heron.standins import base_scene_name
from heron.tasks import Condition, GoalSpec, SubTask

WORK_AREA = "WorkArea"
#: Interaction primitives per verb (GotoLocation, for moving, is not counted as a step).
PRIMITIVES: dict[str, tuple[str, ...]] = {
    "pickup": ("PickupObject", "PutObject"),
    "put_in": ("PickupObject", "PutObject"),
    "put_on": ("PickupObject", "PutObject"),
    "open": ("OpenObject",),
    "close": ("CloseObject",),
    "slice": ("SliceObject",),
    "toggle_on": ("ToggleObjectOn",),
    "toggle_off": ("ToggleObjectOff",),
    "heat": ("ToggleObjectOn", "ToggleObjectOff"),
    "boil": ("ToggleObjectOn", "ToggleObjectOff"),
}


class StepFailed(Exception):
    """A sub-task's precondition does not hold; the message says which and why."""


class StepImpossible(StepFailed):
    """A sub-task no state of the kitchen allows (switching on a Fridge, which AI2-THOR
    cannot toggle): no order of the steps makes it run."""


@dataclass
class World:
    """Mutable state of one kitchen during one run; `copy()` for what-if checks."""

    scene: Scene
    where: dict[str, str] = field(default_factory=dict)
    opened: set[str] = field(default_factory=set)
    sliced: set[str] = field(default_factory=set)
    switched_on: set[str] = field(default_factory=set)
    cooked: set[str] = field(default_factory=set)
    busy: dict[str, str] = field(default_factory=dict)
    work_area: str | None = None
    fetched: set[str] = field(default_factory=set)
    ids: dict[str, str] = field(default_factory=dict)
    holder: dict[str, str] = field(default_factory=dict)
    filled: dict[str, str] = field(default_factory=dict)

    @classmethod
    def initial(cls, scene: Scene, work_area: str | None = None) -> World:
        wa = work_area_object(scene, work_area)
        world = cls(scene=scene, work_area=wa.id)
        states = data_table("scene_states.json")["scenes"].get(base_scene_name(scene.name), {})
        open_ids = set(states.get("initially_open", []))
        on_ids = set(states.get("initially_on", []))
        for type_name in scene.types():
            obj = choose_instance(scene, type_name, wa)
            # Containment rule: only things that can be picked up are inside something. The
            # scene data lists some appliances inside a Cabinet (FloorPlan19's Fridge) from
            # overlapping boxes; a fixed object is never enclosed.
            parent = _parent(scene, obj) if obj.pickupable else None
            world.where[type_name] = parent.type if parent else "Floor"
            world.ids[type_name] = obj.id
            world.holder[type_name] = parent.id if parent else ""
            if obj.id in open_ids:
                world.opened.add(type_name)
            if obj.id in on_ids:
                world.switched_on.add(type_name)
        return world

    def copy(self) -> World:
        return World(
            self.scene,
            dict(self.where),
            set(self.opened),
            set(self.sliced),
            set(self.switched_on),
            set(self.cooked),
            dict(self.busy),
            self.work_area,
            set(self.fetched),
            dict(self.ids),
            dict(self.holder),
            dict(self.filled),
        )

    def _enclosed(self, type_name: str) -> str | None:
        """The closed container holding `type_name`, following containers outwards."""
        seen = set()
        current = self.where.get(type_name)
        while current and current not in seen and current not in (WORK_AREA, "Floor"):
            seen.add(current)
            if self._openable(current) and current not in self.opened:
                return current
            current = self.where.get(current)
        return None

    def _openable(self, type_name: str) -> bool:
        return self.scene.has_type(type_name) and any(o.openable for o in self.scene.of_type(type_name))

    def _toggleable(self, type_name: str) -> bool:
        return self.scene.has_type(type_name) and any(o.toggleable for o in self.scene.of_type(type_name))

    def check(self, task: SubTask) -> None:
        """Raise StepFailed if `task` cannot start now (StepImpossible if it never can)."""
        t, o, r = task.id, task.obj, task.target
        if task.verb in ("open", "close") and not self._openable(o):
            raise StepImpossible(f"{t}: a {o} cannot be opened or closed")
        if task.verb in ("toggle_on", "toggle_off") and not self._toggleable(o):
            raise StepImpossible(f"{t}: a {o} cannot be switched on or off (AI2-THOR cannot toggle it)")
        if o in self.busy:
            raise StepFailed(f"{t}: the {o} is being used by {self.busy[o]}")
        shut = self._enclosed(o)
        if task.verb in ("pickup", "put_in", "put_on", "slice") and shut:
            raise StepFailed(f"{t}: the {o} is inside the closed {shut}; open it first")
        if task.verb == "slice" and self.where.get(o) != WORK_AREA:
            raise StepFailed(f"{t}: the {o} has not been fetched to the work area")
        if task.verb in ("put_in", "put_on") and o not in self.fetched:
            raise StepFailed(f"{t}: the {o} has not been fetched yet")
        if task.verb in ("put_in", "put_on"):
            assert r is not None
            if r != WORK_AREA_TYPE and self._openable(r) and r not in self.opened:
                raise StepFailed(f"{t}: the {r} is closed")
            if r != WORK_AREA_TYPE and (shut_r := self._enclosed(r)):
                raise StepFailed(f"{t}: the {r} is inside the closed {shut_r}")
        if task.verb == "slice" and self.where.get("Knife") != WORK_AREA:
            raise StepFailed(f"{t}: no knife has been fetched")
        if task.verb == "open" and o in self.opened:
            raise StepFailed(f"{t}: the {o} is already open")
        if task.verb == "close" and o not in self.opened:
            raise StepFailed(f"{t}: the {o} is not open")
        if task.verb == "toggle_on" and o in self.switched_on:
            raise StepFailed(f"{t}: the {o} is already on")
        if task.verb == "toggle_off" and o not in self.switched_on:
            raise StepFailed(f"{t}: the {o} is not on")
        if task.verb in ("heat", "boil"):
            assert r is not None
            if self.where.get(o) != r:
                raise StepFailed(f"{t}: the {o} is not in or on the {r}")
            if self._openable(r) and r in self.opened:
                raise StepFailed(f"{t}: close the {r} before heating")

    def start(self, task: SubTask, agent: str) -> None:
        self.check(task)
        self.busy[task.obj] = agent

    def finish(self, task: SubTask, at: str | None = None) -> None:
        """Apply the effects of a finished task (`at`: the scene id a put went in/on, if known)."""
        self.busy.pop(task.obj, None)
        o, r = task.obj, task.target
        if task.verb == "pickup":
            self.where[o] = WORK_AREA
            self.fetched.add(o)
            self.holder[o] = self.work_area or ""
        elif task.verb in ("put_in", "put_on"):
            assert r is not None
            self.where[o] = WORK_AREA if r == WORK_AREA_TYPE else r
            default = self.work_area if r == WORK_AREA_TYPE else self.ids.get(r)
            self.holder[o] = at or default or ""
        elif task.verb == "open":
            self.opened.add(o)
        elif task.verb == "close":
            self.opened.discard(o)
        elif task.verb == "slice":
            if o not in self.sliced and o in self.ids:
                self.ids[o] = f"{self.ids[o]}|{piece_type(o)}_0"
            self.sliced.add(o)
        elif task.verb == "toggle_on":
            self.switched_on.add(o)
            self._toggled_on(o)
        elif task.verb == "toggle_off":
            self.switched_on.discard(o)
        elif task.verb in ("heat", "boil"):
            self.cooked.add(o)
            self.cooked.update(k for k, v in self.where.items() if v == o)  # what is inside cooks too

    def _toggled_on(self, appliance: str) -> None:
        """What switching an appliance on does to its contents (data/appliances.yaml)."""
        rule = data_table("appliances.yaml")["toggle_effects"].get(appliance)
        if rule is None:
            return
        inside = [k for k, v in self.where.items() if v == rule["contents"]]
        if rule.get("cooks"):
            self.cooked.update(inside)
        if rule.get("fills"):
            self.filled.update({k: rule["fills"] for k in inside})

    def holds(self, cond: Condition) -> bool:
        o, rel = cond.obj, cond.relation
        simple = {
            "sliced": o in self.sliced,
            "cooked": o in self.cooked,
            "open": o in self.opened,
            "closed": o not in self.opened,
            "switched_on": o in self.switched_on,
            "switched_off": o not in self.switched_on,
        }
        if rel in simple:
            return simple[rel]
        if rel == "filled":
            return self.filled.get(o) == cond.target
        target = WORK_AREA if cond.target == WORK_AREA_TYPE else cond.target
        inside = self.where.get(cond.obj) == target
        return inside if cond.relation in ("in", "on") else not inside

    def unmet(self, goal: GoalSpec | None) -> list[str]:
        """Goal conditions the current state does not meet."""
        return [str(c) for c in (goal.conditions if goal else ()) if not self.holds(c)]


def _parent(scene: Scene, obj: SceneObject) -> SceneObject | None:
    for ref in obj.parent_receptacles:
        try:
            return scene.get(ref)
        except Exception:
            continue
    return None


def piece_type(type_name: str) -> str:
    """The AI2-THOR type of the pieces slicing `type_name` spawns (object types table)."""
    types = data_table("object_types.json")["types"]
    if f"{type_name}Sliced" not in types and f"{type_name}Cracked" in types:
        return f"{type_name}Cracked"
    return f"{type_name}Sliced"


def primitive_count(task: SubTask) -> int:
    """Interaction primitives of a sub-task (the paper's Total Steps counts these)."""
    return len(PRIMITIVES[task.verb])
