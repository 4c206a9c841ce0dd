"""`AI2ThorExecutor`: robot tasks carried out on an `ai2thor.controller.Controller`.

Each task becomes `TeleportFull` next to the object and the interaction primitives
(`heron.executors.thor_actions`), with ids and positions read from the controller's
own object metadata at that moment: after `SliceObject` the grounded `Tomato|…` is
gone and its first `TomatoSliced` piece is used; a bowl is wherever AI2-THOR has it.
The first action AI2-THOR refuses ends the task as failed with its `errorMessage`,
which the Session treats like any failed step. A heating task switches its appliance
on and leaves it on for its process: it is switched off when the driver says the task
is over (`task_ended`), as the export switches it off at the task's end. `ai2thor` is imported only when no
controller is passed (`pip install 'heron-hrc[ai2thor]'`); tests pass the fake.
"""

from __future__ import annotations

import asyncio
import math
import threading
from collections.abc import Sequence
from typing import Any

from heron.errors import ExecutorError
from heron.executors import ExecutionResult
from heron.executors.thor_actions import (
    APPLIANCES,
    VISIBILITY_DISTANCE,
    Act,
    Goto,
    Standing,
    compatible,
    intents,
    knob_for,
    step_payload,
)
from heron.executors.thor_stream import RENDERING, ThorIds, open_controller, proxies_of
from heron.grounding import Grounding
from heron.scene import Scene
from heron.standins import base_scene_name
from heron.tasks import SubTask
from heron.world import piece_type


class AI2ThorExecutor:
    """Runs tasks as agent `agents.index(agent)` of a (multi-agent) AI2-THOR controller."""

    def __init__(
        self,
        scene: Scene | str = "FloorPlan1",
        controller: Any = None,
        agents: Sequence[str] = ("human", "robot"),
        speed: float = 1.0,
        backend: str = "ai2thor",
        visibility_distance: float = VISIBILITY_DISTANCE,
    ) -> None:
        from heron.api import resolve_scene

        self.scene = resolve_scene(scene) if isinstance(scene, str) else scene
        self.agents = list(agents)
        self.speed = speed
        self.ids = ThorIds(proxies_of(self.scene))
        self.standing = Standing(self.scene, reach=visibility_distance)
        if controller is None:
            options = {
                "scene": base_scene_name(self.scene.name),
                "agentCount": len(self.agents),
                "gridSize": 0.25,
                "snapToGrid": False,
                "visibilityDistance": visibility_distance,
                "fieldOfView": 90,
                **RENDERING,
            }
            controller = open_controller({"controller": options}, backend=backend)
        self.controller = controller
        self._lock = threading.Lock()
        #: Appliances left on for a heating task, by task id: (agent index, the switch).
        self.kept_on: dict[str, tuple[int, str]] = {}

    async def execute(
        self, agent: str, task: SubTask, locations: Grounding, seconds: float
    ) -> ExecutionResult:
        """Do `task`; paced to `seconds / speed` of wall time; failed with AI2-THOR's message."""
        if agent not in self.agents:
            return ExecutionResult.failed(
                0.0, f"agent {agent!r} has no AI2-THOR agentId (known: {self.agents})"
            )
        done, result = await asyncio.to_thread(self._run, agent, task, locations, seconds)
        if math.isfinite(self.speed) and self.speed > 0 and result.ok:
            await asyncio.sleep(max(0.0, seconds) / self.speed)
        return result if result.ok else result.replace(seconds=seconds * done)

    # ------------------------------------------------------------------ controller side
    def _run(self, agent: str, task: SubTask, g: Grounding, seconds: float) -> tuple[float, ExecutionResult]:
        """Step the task's actions; (fraction of them done, result)."""
        index = self.agents.index(agent)
        with self._lock:
            objects = self._objects()
            obj = self._current(g.obj, objects)
            if obj is None:
                missing = f"{self.ids(g.obj)} is not in the AI2-THOR scene {self.scene.name}"
                return 0.0, ExecutionResult.failed(0.0, missing)
            dest = self.ids(g.end if task.verb == "pickup" else (g.target or g.end))
            switch = self._switch(task, obj, g, objects)
            steps = intents(task, obj, dest, switch, lambda oid: self._where(oid))
            if task.verb in ("heat", "boil") and switch is not None:
                steps.pop()  # the ToggleObjectOff: at the task's end (`task_ended`), after its process
            for n, step in enumerate(steps):
                payload = self._payload(step, index)
                meta = self.controller.step(payload).metadata
                if not meta.get("lastActionSuccess", False):
                    error = meta.get("errorMessage") or "no error message"
                    reason = f"AI2-THOR {payload['action']} failed: {error}"
                    return n / len(steps), ExecutionResult.failed(0.0, reason)
            if task.verb in ("heat", "boil") and switch is not None:
                self.kept_on[task.id] = (index, switch)
        return 1.0, ExecutionResult.completed(seconds)

    async def task_ended(self, agent: str, task: SubTask) -> None:  # noqa: ARG002 (the hook's signature)
        """The task is over (its process too): switch off the appliance it left on, if any."""
        await asyncio.to_thread(self._switch_off, task)

    def _switch_off(self, task: SubTask) -> None:
        with self._lock:
            kept = self.kept_on.pop(task.id, None)
            if kept is None:
                return
            index, switch = kept
            x, z = self._where(switch)
            for step in (Goto(switch, x, z), Act("ToggleObjectOff", switch)):
                payload = self._payload(step, index)
                meta = self.controller.step(payload).metadata
                if not meta.get("lastActionSuccess", False):
                    error = meta.get("errorMessage") or "no error message"
                    raise ExecutorError(f"{task.id}: AI2-THOR {payload['action']} failed: {error}")

    def _objects(self) -> dict[str, dict]:
        return {o["objectId"]: o for o in self.controller.last_event.metadata["objects"]}

    def _current(self, heron_id: str, objects: dict[str, dict]) -> str | None:
        """The grounded object, or after slicing its lowest-numbered piece."""
        thor = self.ids(heron_id)
        if thor in objects:
            return thor
        kind = piece_type(thor.split("|")[0])
        pieces = sorted(i for i in objects if i.startswith(f"{thor}|{kind}_"))
        return pieces[0] if pieces else None

    def _where(self, obj_id: str) -> tuple[float, float]:
        p = self._objects().get(obj_id, {}).get("position")
        if p is None:
            raise KeyError(obj_id)
        return float(p["x"]), float(p["z"])

    def _switch(self, task: SubTask, obj: str, g: Grounding, objects: dict[str, dict]) -> str | None:
        if task.verb in ("toggle_on", "toggle_off"):
            return self._knob(obj)
        if task.verb not in ("heat", "boil"):
            return None
        chain = objects.get(obj, {}).get("parentReceptacles") or []
        appliance = next((p for p in chain if p.split("|")[0] in APPLIANCES), None)
        return self._knob(appliance or self.ids(g.target or g.obj))

    def _knob(self, obj_id: str) -> str:
        if obj_id.split("|")[0] == "StoveBurner":
            return knob_for(self.scene.name, obj_id) or obj_id
        return obj_id

    def _payload(self, step: Goto | Act, index: int) -> dict:
        if isinstance(step, Goto):
            return {**self.standing.pose(step, index, self._others(index)), "agentId": index}
        force = False
        if step.action == "PutObject":
            held = self.controller.last_event.events[index].metadata.get("inventoryObjects") or [{}]
            kinds = {o["objectId"]: o["objectType"] for o in self.controller.last_event.metadata["objects"]}
            held_type = kinds.get(held[0].get("objectId", ""), "")
            force = not compatible(held_type, kinds.get(step.object_id, ""))
        return step_payload(Act(step.action, step.object_id, force), index)

    def _others(self, index: int) -> list[tuple[float, float]]:
        events = getattr(self.controller.last_event, "events", None) or []
        out = []
        for i, ev in enumerate(events):
            if i != index:
                p = ev.metadata["agent"]["position"]
                out.append((float(p["x"]), float(p["z"])))
        return out
