"""A small stand-in for `ai2thor.controller.Controller`, so CI can check streams without Unity.

It loads HERON's bundled copy of an iTHOR kitchen (object ids, positions, receptacles,
initial open/on states and which StoveKnob switches which StoveBurner) and applies the
AI2-THOR rules a HERON stream depends on, as the documentation states them:

- Controller initialisation (`scene`, `agentCount`, `gridSize`, `visibilityDistance`,
  `fieldOfView`, `snapToGrid`; rendering options are accepted and have no effect):
  https://ai2thor.allenai.org/ithor/documentation/initialization/
- Visibility: an object is interactable when it is within `visibilityDistance` of the
  agent's vertical axis, in the camera frame (here: within half the field of view of the
  agent's heading) and not obstructed (here: not inside a closed receptacle):
  https://ai2thor.allenai.org/ithor/documentation/concepts
- `PickupObject` (hand must be empty; `forceAction` ignores visibility; a picked-up
  receptacle takes its contents along), `PutObject` (into the receptacle `objectId`; an
  openable receptacle must be open; `forceAction` lifts the object/receptacle type
  restrictions): https://ai2thor.allenai.org/ithor/documentation/interactive-physics and
  https://github.com/allenai/ai2thor/issues/367
- `OpenObject`/`CloseObject`, `SliceObject` (the object is replaced by pieces of type
  `<Type>Sliced` — `EggCracked` for an egg — whose ids extend the original id:
  `Tomato|…|TomatoSliced_0`), `ToggleObjectOn`/`Off`, cooking by an active heat source:
  https://ai2thor.allenai.org/ithor/documentation/object-state-changes/ and
  https://ai2thor.allenai.org/ithor/documentation/objects/object-types
- `TeleportFull` (`position`, `rotation`, `horizon`, `standing`) and, with
  `agentCount` > 1, one agent per `agentId`:
  https://ai2thor.allenai.org/ithor/documentation/navigation/

What it does not model: rendering, physics collisions between objects, exact placement
spots, the number of pieces per sliced type (it spawns two, one for an egg), and the
per-receptacle capacity. Two further rules are HERON's own, as in its symbolic world:
an open Microwave cannot be switched on, and two agents cannot stand on one grid point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from heron.data_tables import data_table
from heron.errors import ExecutorError, SceneError
from heron.scene import Scene, load_scene

HEAT_SOURCES = ("Microwave", "StoveBurner", "Toaster")
ROTATION_TOL = 1e-6


@dataclass
class FakeEvent:
    """What `controller.step` returns: `metadata` of the acting agent, `events` per agent."""

    metadata: dict[str, Any]
    events: list[FakeEvent] = field(default_factory=list)


class ActionFailed(Exception):
    """Internal: the action fails with this errorMessage (the state is unchanged)."""


class FakeController:
    """AI2-THOR's rules on HERON's scene data; `step(action=..., **params)` like the real one."""

    def __init__(
        self,
        scene: str = "FloorPlan1",
        agentCount: int = 1,
        gridSize: float = 0.25,
        visibilityDistance: float = 1.5,
        fieldOfView: float = 90.0,
        snapToGrid: bool = True,
        **rendering: Any,
    ) -> None:
        try:
            data: Scene = load_scene(scene)
        except SceneError as exc:
            raise ExecutorError(f"fake AI2-THOR controller: {exc}") from None
        if agentCount < 1:
            raise ExecutorError(f"agentCount must be at least 1, got {agentCount}")
        self.scene_name, self.agent_count, self.grid = data.name, agentCount, gridSize
        self.visibility, self.fov, self.snap = visibilityDistance, fieldOfView, snapToGrid
        self.rendering = rendering
        self.reachable = [(p.x, p.z) for p in data.reachable_positions] or [
            (data.agent_start.x, data.agent_start.z)
        ]
        states = data_table("scene_states.json")["scenes"].get(data.name, {})
        self.controls: dict[str, list[str]] = states.get("controls", {})
        self.types = data_table("object_types.json")["types"]
        self.objects = self._objects_of(data, states)
        sx, sz = data.agent_start.x, data.agent_start.z
        spots = sorted(self.reachable, key=lambda p: (math.hypot(p[0] - sx, p[1] - sz), p))
        # agent i starts on the i-th reachable point nearest the scene's start
        self.agents: list[dict[str, Any]] = [
            {
                "position": {"x": x, "y": data.agent_start.y, "z": z},
                "rotation": 0.0,
                "horizon": 0.0,
                "standing": True,
                "held": None,
            }
            for x, z in spots[:agentCount]
        ]
        self.history: list[dict[str, Any]] = []
        self.last_event = self._event(0, "Initialize", True, "")

    @staticmethod
    def _objects_of(data: Scene, states: dict[str, Any]) -> dict[str, dict[str, Any]]:
        """Every scene object's metadata and state at reset."""
        by_id = {x.id: x for x in data.objects}

        def holds(p: str, o: Any) -> bool:
            """The scene data also lists contents as parents (a Cabinet "in" its Mug): a container
            must be a receptacle, and only what can be picked up is inside something (world.py's
            rule: FloorPlan19's data lists its Fridge inside a Cabinet, from overlapping boxes;
            AI2-THOR sees a fridge whatever its metadata says)."""
            q = by_id.get(p)
            return q is not None and p != o.id and q.receptacle and o.pickupable

        objects: dict[str, dict[str, Any]] = {}
        for o in data.objects:
            parent = next((p for p in o.parent_receptacles if holds(p, o)), None)
            objects[o.id] = {
                "objectId": o.id,
                "objectType": o.type,
                "position": {"x": o.position.x, "y": o.position.y, "z": o.position.z},
                "pickupable": o.pickupable,
                "receptacle": o.receptacle,
                "openable": o.openable,
                "sliceable": o.sliceable,
                "toggleable": o.toggleable,
                "cookable": o.cookable,
                "parent": parent,
                "isOpen": o.id in states.get("initially_open", []),
                "isToggled": o.id in states.get("initially_on", []),
                "isSliced": False,
                "isCooked": False,
                "heated": False,
                "isFilledWithLiquid": False,
                "heldBy": None,
            }
        return objects

    # ------------------------------------------------------------------ stepping
    def step(self, action: str | dict | None = None, **params: Any) -> FakeEvent:
        """Run one action; failures are reported in metadata, never raised (as in AI2-THOR)."""
        if isinstance(action, dict):
            params = {**action, **params}
            action = params.pop("action", None)
        else:
            params.pop("action", None)
        agent = params.pop("agentId", 0)
        try:
            if not isinstance(agent, int) or not 0 <= agent < self.agent_count:
                raise ActionFailed(
                    f"agentId {agent} is out of range: the controller has agentCount={self.agent_count}"
                )
            handler = getattr(self, f"_do_{action}", None)
            if handler is None:
                raise ActionFailed(f"Invalid action: {action!r}")
            handler(agent, **params)
            ok, message = True, ""
        except ActionFailed as exc:
            ok, message = False, str(exc)
        except TypeError as exc:
            ok, message = False, f"{action}: bad parameters ({exc})"
        self.history.append({"action": action, "agentId": agent, **params, "success": ok, "error": message})
        acting = agent if isinstance(agent, int) and 0 <= agent < self.agent_count else 0
        self.last_event = self._event(acting, str(action), ok, message)
        return self.last_event

    def stop(self) -> None:
        """Nothing to shut down (the real controller stops Unity)."""

    # ------------------------------------------------------------------ queries
    def position(self, obj_id: str) -> tuple[float, float, float]:
        """Where an object is now: in a hand, inside a carried receptacle, or where it lies."""
        obj = self.objects[obj_id]
        if obj["heldBy"] is not None:
            p = self.agents[obj["heldBy"]]["position"]
            return p["x"], p["y"], p["z"]
        parent = obj["parent"]
        if parent is not None and self.objects[parent]["pickupable"]:
            return self.position(parent)
        p = obj["position"]
        return p["x"], p["y"], p["z"]

    def chain(self, obj_id: str) -> list[str]:
        """The receptacles holding `obj_id`, innermost first."""
        out, current = [], self.objects[obj_id]["parent"]
        # the scene data has containment cycles (two cabinets listed inside each other): stop at one
        while current is not None and current not in out and current != obj_id:
            out.append(current)
            current = self.objects[current]["parent"]
        return out

    def _visible(self, agent: int, obj_id: str) -> str | None:
        """None if the agent can interact with `obj_id`, else why not."""
        if self.objects[obj_id]["heldBy"] == agent:
            return None
        shut = next(
            (c for c in self.chain(obj_id) if self.objects[c]["openable"] and not self.objects[c]["isOpen"]),
            None,
        )
        if shut is not None:
            return f"{obj_id} is not visible: it is inside the closed {shut}"
        a = self.agents[agent]
        x, _, z = self.position(obj_id)
        dx, dz = x - a["position"]["x"], z - a["position"]["z"]
        distance = math.hypot(dx, dz)
        if distance > self.visibility:
            return (
                f"{obj_id} is not visible: {distance:.2f} m away, beyond visibilityDistance {self.visibility}"
            )
        if distance > 1e-6:
            off = abs((math.degrees(math.atan2(dx, dz)) - a["rotation"] + 180.0) % 360.0 - 180.0)
            if off > self.fov / 2 + ROTATION_TOL:
                return f"{obj_id} is not visible: {off:.0f} degrees off the heading (fieldOfView {self.fov})"
        return None

    def _target(self, agent: int, object_id: str | None, force: bool) -> dict[str, Any]:
        if not object_id:
            raise ActionFailed("objectId is required")
        if object_id not in self.objects:
            raise ActionFailed(f"Object ID appears to be invalid: {object_id} is not in the scene")
        if not force and (why := self._visible(agent, object_id)):
            raise ActionFailed(why)
        return self.objects[object_id]

    # ------------------------------------------------------------------ actions
    def _do_Pass(self, agent: int) -> None:
        """Do nothing (a wait)."""

    def _do_TeleportFull(
        self,
        agent: int,
        position: dict,
        rotation: dict | float,
        horizon: float,
        standing: bool,
        forceAction: bool = False,  # noqa: ARG002
    ) -> None:
        x, z = float(position["x"]), float(position["z"])
        if not any(math.hypot(x - px, z - pz) < 1e-3 for px, pz in self.reachable):
            raise ActionFailed(f"TeleportFull: ({x:.2f}, {z:.2f}) is not a reachable position")
        for other, a in enumerate(self.agents):
            if (
                other != agent
                and math.hypot(a["position"]["x"] - x, a["position"]["z"] - z) < self.grid - 1e-6
            ):
                raise ActionFailed(f"TeleportFull: ({x:.2f}, {z:.2f}) collides with agent {other}")
        if not -30.0 <= float(horizon) <= 60.0:
            raise ActionFailed(f"TeleportFull: horizon {horizon} is outside [-30, 60]")
        yaw = float(rotation["y"] if isinstance(rotation, dict) else rotation) % 360.0
        if self.snap and abs(yaw / 90.0 - round(yaw / 90.0)) > 1e-6:
            raise ActionFailed(f"TeleportFull: rotation {yaw} is not a multiple of 90 with snapToGrid=True")
        a = self.agents[agent]
        a["position"] = {"x": x, "y": float(position.get("y", a["position"]["y"])), "z": z}
        a["rotation"], a["horizon"], a["standing"] = yaw, float(horizon), bool(standing)

    def _do_PickupObject(
        self, agent: int, objectId: str | None = None, forceAction: bool = False, **_: Any
    ) -> None:
        obj = self._target(agent, objectId, forceAction)
        if not obj["pickupable"]:
            raise ActionFailed(f"{objectId} is not pickupable")
        if self.agents[agent]["held"] is not None:
            raise ActionFailed(f"agent {agent}'s hand is not empty: it holds {self.agents[agent]['held']}")
        if obj["heldBy"] is not None:
            raise ActionFailed(f"{objectId} is held by agent {obj['heldBy']}")
        obj["heldBy"], obj["parent"] = agent, None
        self.agents[agent]["held"] = objectId

    def _do_PutObject(
        self, agent: int, objectId: str | None = None, forceAction: bool = False, **_: Any
    ) -> None:
        held = self.agents[agent]["held"]
        if held is None:
            raise ActionFailed(f"agent {agent} is not holding anything to put")
        rec = self._target(agent, objectId, forceAction)
        rid: str = rec["objectId"]
        if not rec["receptacle"]:
            raise ActionFailed(f"{rid} is not a receptacle")
        if rid == held or held in self.chain(rid) or rec["heldBy"] is not None:
            raise ActionFailed(f"cannot put {held} into {rid}")
        if rec["openable"] and not rec["isOpen"]:
            raise ActionFailed(f"{rid} is closed; open it first")
        kind = self.objects[held]["objectType"]
        allowed = self.types.get(kind, {}).get("compatible_receptacles", [])
        if not forceAction and rec["objectType"] not in allowed:
            raise ActionFailed(f"{kind} cannot be placed in/on a {rec['objectType']} (use forceAction)")
        obj = self.objects[held]
        obj["heldBy"], obj["parent"] = None, rid
        x, y, z = self.position(rid)
        obj["position"] = {"x": x, "y": y, "z": z}
        self.agents[agent]["held"] = None
        if any(self._active_heat(c) for c in [rid, *self.chain(rid)]):
            self._heat(held)

    def _do_OpenObject(
        self, agent: int, objectId: str | None = None, forceAction: bool = False, openness: float = 1.0
    ) -> None:
        obj = self._target(agent, objectId, forceAction)
        if not obj["openable"]:
            raise ActionFailed(f"{objectId} is not openable")
        if not 0.0 <= openness <= 1.0:
            raise ActionFailed(f"openness {openness} is outside [0, 1]")
        obj["isOpen"] = openness > 0

    def _do_CloseObject(self, agent: int, objectId: str | None = None, forceAction: bool = False) -> None:
        obj = self._target(agent, objectId, forceAction)
        if not obj["openable"]:
            raise ActionFailed(f"{objectId} is not openable")
        obj["isOpen"] = False

    def _do_SliceObject(self, agent: int, objectId: str | None = None, forceAction: bool = False) -> None:
        obj = self._target(agent, objectId, forceAction)
        oid: str = obj["objectId"]
        if not obj["sliceable"] or obj["isSliced"]:
            raise ActionFailed(f"{oid} is not sliceable")
        if obj["heldBy"] is not None:
            raise ActionFailed(f"{oid} is held; put it down to slice it")
        kind = obj["objectType"]
        piece = (
            f"{kind}Cracked"
            if f"{kind}Sliced" not in self.types and f"{kind}Cracked" in self.types
            else f"{kind}Sliced"
        )
        for k in range(1 if piece.endswith("Cracked") else 2):
            pid = f"{oid}|{piece}_{k}"
            self.objects[pid] = {
                **obj,
                "objectId": pid,
                "objectType": piece,
                "sliceable": False,
                "isSliced": False,
                "position": dict(obj["position"]),
                "pickupable": True,
                "receptacle": False,
                "cookable": piece in ("PotatoSliced", "BreadSliced", "EggCracked"),
            }
        for other in self.objects.values():
            if other["parent"] == oid:
                other["parent"] = obj["parent"]
        del self.objects[oid]

    def _do_ToggleObjectOn(self, agent: int, objectId: str | None = None, forceAction: bool = False) -> None:
        self._toggle(agent, objectId, forceAction, on=True)

    def _do_ToggleObjectOff(self, agent: int, objectId: str | None = None, forceAction: bool = False) -> None:
        self._toggle(agent, objectId, forceAction, on=False)

    # ------------------------------------------------------------------ effects
    def _toggle(self, agent: int, object_id: str | None, force: bool, on: bool) -> None:
        obj = self._target(agent, object_id, force)
        object_id = str(obj["objectId"])
        if not obj["toggleable"]:
            raise ActionFailed(f"{object_id} is not toggleable")
        if on and obj["objectType"] == "Microwave" and obj["isOpen"]:
            raise ActionFailed(f"{object_id} is open; close it before switching it on")
        switched = [object_id, *self.controls.get(object_id, [])]
        for sid in switched:
            self.objects[sid]["isToggled"] = on
        if not on:
            return
        for sid in switched:
            if self.objects[sid]["objectType"] in HEAT_SOURCES:
                for oid in [o for o in self.objects if sid in self.chain(o)]:
                    self._heat(oid)
            if self.objects[sid]["objectType"] == "CoffeeMachine":
                for oid in [o for o in self.objects if sid in self.chain(o)]:
                    self.objects[oid]["isFilledWithLiquid"] = self.objects[oid]["objectType"] in (
                        "Mug",
                        "Cup",
                    )

    def _active_heat(self, obj_id: str) -> bool:
        obj = self.objects[obj_id]
        return obj["objectType"] in HEAT_SOURCES and obj["isToggled"]

    def _heat(self, obj_id: str) -> None:
        for oid in [obj_id, *[o for o in self.objects if obj_id in self.chain(o)]]:
            self.objects[oid]["heated"] = True
            self.objects[oid]["isCooked"] = self.objects[oid]["isCooked"] or self.objects[oid]["cookable"]

    def _event(self, agent: int, action: str, ok: bool, message: str) -> FakeEvent:
        def meta(i: int) -> dict[str, Any]:
            a = self.agents[i]
            return {
                "lastAction": action,
                "lastActionSuccess": ok if i == agent else True,
                "errorMessage": message if i == agent else "",
                "agent": {
                    "position": dict(a["position"]),
                    "rotation": {"x": 0.0, "y": a["rotation"], "z": 0.0},
                    "cameraHorizon": a["horizon"],
                    "isStanding": a["standing"],
                },
                "inventoryObjects": [{"objectId": a["held"]}] if a["held"] else [],
                "objects": [self._public(oid) for oid in self.objects],
            }

        events = [FakeEvent(meta(i)) for i in range(self.agent_count)]
        return FakeEvent(events[agent].metadata, events)

    def _public(self, oid: str) -> dict[str, Any]:
        obj = self.objects[oid]
        x, y, z = self.position(oid)
        return {
            **{k: v for k, v in obj.items() if k not in ("parent", "heldBy", "heated")},
            "position": {"x": x, "y": y, "z": z},
            "parentReceptacles": self.chain(oid) or None,
            "temperature": "Hot" if obj["heated"] else "RoomTemp",
            "isPickedUp": obj["heldBy"] is not None,
        }
