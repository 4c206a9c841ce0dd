"""`heron export --format ai2thor`: a two-agent AI2-THOR action stream, and its replay.

The plan's schedule is executed in HERON's symbolic world in time order (a task's
effects apply at its end, before anything that starts then); each task's primitives
are generated at its start from the world's ids and holders at that moment, so a
sliced tomato is `Tomato|…|TomatoSliced_0` and the bowl is wherever it was put. The
primitives are spread over the task's scheduled interval and merged across agents
into one time-ordered stream with `wait`s, which a controller initialised with the
header (`agentCount` = the team size) replays action by action.

Stand-ins (Chicken played by Bread in a benchmark scene `FloorPlan1:chicken`, Flour by a
Bottle in `FloorPlan1+Flour=Bottle`) are written with the real AI2-THOR ids, the
controller is given the kitchen they come from (`FloorPlan1`), and the header lists them
so the goal can be checked on the real types.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

from heron.data_tables import data_table
from heron.errors import ExecutorError, InputFileError
from heron.executors.thor_actions import (
    APPLIANCES,
    Act,
    Goto,
    Standing,
    compatible,
    intents,
    knob_for,
    step_payload,
)
from heron.grounding import WORK_AREA_TYPE, Grounding, ground_graph
from heron.model import Frozen
from heron.scene import Scene
from heron.standins import base_scene_name
from heron.tasks import Condition, SubTask
from heron.world import StepFailed, World, piece_type

FORMAT = "heron-ai2thor"
VERSION = 1
RENDERING = {"renderDepthImage": False, "renderInstanceSegmentation": False, "width": 600, "height": 600}


def proxies_of(scene: Scene) -> dict[str, str]:
    """HERON type -> AI2-THOR type of every relabelled object, as the scene's name records it.

    A benchmark scene `FloorPlanN:task` has its task's proxies (Chicken played by Bread), a
    scene with stand-ins `FloorPlan1+Flour=Bottle+…` the ones after `+`; a plain kitchen none.
    """
    head, *parts = scene.name.split("+")
    proxies: dict[str, str] = {}
    if ":" in head:
        task = data_table("benchmarks/paper.yaml")["tasks"].get(head.split(":", 1)[1], {})
        proxies.update({new: old for old, new in (task.get("proxies") or {}).items()})
    for part in parts:
        new, sep, old = part.partition("=")
        if sep and new and old:
            proxies[new] = old
    return proxies


class ThorIds:
    """Translate HERON ids of a relabelled scene back to AI2-THOR's (`Chicken|…` -> `Bread|…`)."""

    def __init__(self, proxies: dict[str, str]) -> None:
        self.proxies = proxies

    def __call__(self, heron_id: str) -> str:
        parts = heron_id.split("|")
        kind = parts[0]
        if kind not in self.proxies:
            return heron_id
        real = self.proxies[kind]
        parts[0] = real
        if len(parts) > 4:
            parts[-1] = parts[-1].replace(piece_type(kind), piece_type(real), 1)
        return "|".join(parts)

    def type_of(self, thor_id: str) -> str:
        last = thor_id.split("|")
        return last[-1].rsplit("_", 1)[0] if len(last) > 4 else last[0]


class _WorldView:
    """Ids, positions and switches as HERON's symbolic world has them now."""

    def __init__(self, world: World, scene: Scene) -> None:
        self.world, self.scene = world, scene
        self.initial_id = dict(world.ids)

    def tracked(self, obj_id: str) -> str | None:
        return next((t for t, i in self.world.ids.items() if i == obj_id), None)

    def where(self, obj_id: str) -> tuple[float, float]:
        kind = self.tracked(obj_id)
        if kind is not None and kind in self.world.fetched:  # moved: it is where its holder is
            return self.where(self.world.holder[kind])
        p = self.scene.get(self.initial_id[kind] if kind else obj_id).position
        return p.x, p.z

    def appliance(self, obj_type: str) -> str | None:
        """The appliance heating `obj_type`: up its holders to a Microwave, StoveBurner, …"""
        current = self.world.holder.get(obj_type)
        for _ in range(8):
            if not current:
                return None
            if self.scene.get(current).type in APPLIANCES:
                return current
            kind = self.tracked(current)
            current = self.world.holder.get(kind) if kind else None
        return None

    def switch(self, obj_id: str | None) -> str | None:
        if obj_id and self.scene.get(obj_id).type == "StoveBurner":
            knob = knob_for(self.scene.name, obj_id)
            if knob is None:
                raise ExecutorError(
                    f"no StoveKnob switches {obj_id} in the data of {base_scene_name(self.scene.name)}; "
                    "AI2-THOR turns a burner on only by its knob (heron/data/scene_states.json, controls)"
                )
            return knob
        return obj_id


def _task_intents(task: SubTask, view: _WorldView, grounded: Grounding) -> list[Goto | Act]:
    """Primitives of `task` now: the grounded instance, or the piece the world says acts for it."""
    world = view.world
    sliced = world.ids[task.obj] != view.initial_id[task.obj]
    obj = world.ids[task.obj] if sliced else grounded.obj
    target = grounded.target
    dest = world.work_area if task.verb == "pickup" or task.target == WORK_AREA_TYPE else target
    switch = None
    if task.verb in ("toggle_on", "toggle_off"):
        switch = view.switch(obj)
    elif task.verb in ("heat", "boil"):
        switch = view.switch(view.appliance(task.obj) or target)
    return intents(task, obj, dest, switch, view.where)


def _timeline(plan, scene: Scene) -> list[tuple[float, int, int, str, Goto | Act]]:
    """(time, agent index, order, task, intent) for every primitive, from the world step by step."""
    agents = [a.id for a in plan.problem.agents]
    grounding = ground_graph(plan.graph, scene, plan.estimate.work_area)
    world = World.initial(scene, plan.estimate.work_area)
    view = _WorldView(world, scene)
    marks = [(e.start, 1, e) for e in plan.schedule.entries] + [(e.end, 0, e) for e in plan.schedule.entries]
    marks.sort(key=lambda m: (m[0], m[1], agents.index(m[2].agent), m[2].task))
    items: list[tuple[float, int, int, str, Goto | Act]] = []
    for t, kind, entry in marks:
        task = plan.graph.get(entry.task)
        if kind == 0:
            world.finish(task, at=grounding[task.id].target if task.verb in ("put_in", "put_on") else None)
            continue
        try:
            world.start(task, entry.agent)
        except StepFailed as exc:
            raise ExecutorError(
                f"the plan does not execute in the symbolic world at {t:.2f}s: {exc}"
            ) from None
        steps = _task_intents(task, view, grounding[task.id])
        # the agent's primitives fill its attended part (an unattended process runs on alone);
        # a heated thing's appliance is switched off when its process is over, at the task's end
        later = [steps[0], steps.pop()] if task.verb in ("heat", "boil") else []
        span = max(0.0, entry.end - entry.start - plan.problem.task(entry.task).unattended)
        timed = [(t + j * span / len(steps), s) for j, s in enumerate(steps)]
        timed += [(entry.end, s) for s in later]
        for when, step in timed:
            items.append((round(when, 3), agents.index(entry.agent), len(items), task.id, step))
    items.sort(key=lambda i: (i[0], i[1], i[2]))
    return _back_in_place(items)


def _back_in_place(
    items: list[tuple[float, int, int, str, Goto | Act]],
) -> list[tuple[float, int, int, str, Goto | Act]]:
    """An agent who went to switch an appliance off in the middle of another of its tasks
    goes back to where that task had it before its next interaction."""
    out: list[tuple[float, int, int, str, Goto | Act]] = []
    at: dict[int, str] = {}  # agent -> the task whose Goto it did last
    last: dict[tuple[int, str], Goto] = {}
    for item in items:
        _, agent, _, task, step = item
        if isinstance(step, Goto):
            last[agent, task], at[agent] = step, task
        elif at.get(agent) != task and (agent, task) in last:
            out.append((*item[:4], last[agent, task]))
            at[agent] = task
        out.append(item)
    return out


def export_stream(plan, scene: Scene) -> dict:
    """The export document: a header (controller initialisation, agents, goal) and the stream."""
    agents = list(plan.problem.agents)
    ids = ThorIds(proxies_of(scene))
    items = _timeline(plan, scene)
    standing = Standing(scene)
    standing.reach = standing.needed_reach([(s.x, s.z) for *_, s in items if isinstance(s, Goto)])
    starts = standing.starts(len(agents))
    here = [(p["position"]["x"], p["position"]["z"]) for p in starts]
    stream: list[dict] = [
        {"type": "action", "t": 0.0, "agent": a.id, "task": None, "step": {**starts[i], "agentId": i}}
        for i, a in enumerate(agents)
    ]
    clock = 0.0
    for t, i, _, task, step in items:
        if t > clock + 1e-9:
            stream.append({"type": "wait", "seconds": round(t - clock, 3)})
            clock = t
        if isinstance(step, Goto):
            payload = standing.pose(step, i, [p for k, p in enumerate(here) if k != i])
            here[i] = (payload["position"]["x"], payload["position"]["z"])
            payload["agentId"] = i
        else:
            thor = ids(step.object_id)
            force = step.action == "PutObject" and not compatible(
                ids.type_of(_held(stream, i)), ids.type_of(thor)
            )
            payload = step_payload(Act(step.action, thor, force), i)
        stream.append({"type": "action", "t": t, "agent": agents[i].id, "task": task, "step": payload})
    base = base_scene_name(scene.name)
    controller = {
        "scene": base,
        "agentCount": len(agents),
        "gridSize": 0.25,
        "snapToGrid": False,
        "visibilityDistance": standing.reach,
        "fieldOfView": 90,
        **RENDERING,
    }
    goal = plan.graph.goal
    return {
        "format": FORMAT,
        "version": VERSION,
        "scene": base,
        "heron_scene": scene.name,
        "controller": controller,
        "agents": [
            {"name": a.id, "kind": a.kind, "agentId": i, "start": starts[i]} for i, a in enumerate(agents)
        ],
        "proxies": ids.proxies,
        "goal": goal.utterance if goal else "",
        "goal_conditions": [str(c) for c in goal.conditions] if goal else [],
        "makespan": plan.schedule.makespan,
        "steps": stream,
    }


def _held(stream: list[dict], agent: int) -> str:
    """The id this agent picked up last (what a PutObject puts)."""
    for item in reversed(stream):
        step = item.get("step") or {}
        if step.get("agentId") == agent and step.get("action") == "PickupObject":
            return step["objectId"]
    raise ExecutorError(f"agent {agent} puts an object it never picked up")


# ---------------------------------------------------------------------- replay
class ReplayOutcome(Frozen):
    """How a replay went: every action succeeded and the goal holds, or where it stopped and why."""

    ok: bool
    actions: int
    total: int
    failed_step: int | None = None
    task: str | None = None
    action: dict | None = None
    error: str = ""
    unmet: tuple[str, ...] = ()

    def summary(self) -> str:
        if self.failed_step is not None:
            return (
                f"step {self.failed_step} ({self.task or 'start pose'}: {self.action}) failed: {self.error}"
            )
        if self.unmet:
            return f"all {self.actions} actions succeeded but the goal is not met: {', '.join(self.unmet)}"
        return f"all {self.actions} actions succeeded and the goal holds"


def check_export(data: Any, source: str = "the export") -> dict:
    """The export document, or an InputFileError saying what is wrong with it."""
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise InputFileError(
            f'{source} is not a HERON AI2-THOR export (no "format": "{FORMAT}"); '
            "write one with `heron export GOAL --format ai2thor --out FILE`"
        )
    if data.get("version") != VERSION:
        raise InputFileError(
            f"{source} has export version {data.get('version')!r}; this HERON reads {VERSION}"
        )
    for key in ("controller", "steps", "agents"):
        if key not in data:
            raise InputFileError(f"{source} lacks {key!r}")
    return data


def replay_stream(
    data: dict,
    controller: Any,
    speed: float = math.inf,
    sleep: Callable[[float], None] = time.sleep,
    progress: Callable[[int, int], None] | None = None,
) -> ReplayOutcome:
    """Step every action on `controller` (waits scaled by 1/speed); stop at the first failure.
    `progress(done, total)`: once before the first action and after each one."""
    check_export(data)
    steps = data["steps"]
    actions = [s for s in steps if s.get("type") == "action"]
    done = 0
    if progress is not None:
        progress(0, len(actions))
    for n, item in enumerate(steps):
        if item.get("type") == "wait":
            if math.isfinite(speed) and speed > 0:
                sleep(float(item["seconds"]) / speed)
            continue
        event = controller.step(dict(item["step"]))
        meta = event.metadata
        if not meta.get("lastActionSuccess", False):
            return ReplayOutcome(
                ok=False,
                actions=done,
                total=len(actions),
                failed_step=n,
                task=item.get("task"),
                action=item["step"],
                error=meta.get("errorMessage") or "no error message",
            )
        done += 1
        if progress is not None:
            progress(done, len(actions))
    unmet = goal_unmet(
        controller.last_event.metadata["objects"], data.get("goal_conditions", []), data.get("proxies", {})
    )
    return ReplayOutcome(ok=not unmet, actions=done, total=len(actions), unmet=tuple(unmet))


def goal_unmet(objects: list[dict], conditions: list[str], proxies: dict[str, str]) -> list[str]:
    """Goal conditions (HERON's vocabulary) that AI2-THOR object metadata does not meet."""
    return [c for c in conditions if not _holds(Condition.parse(c), objects, proxies)]


def _holds(cond: Condition, objects: list[dict], proxies: dict[str, str]) -> bool:
    kind = proxies.get(cond.obj, cond.obj)
    pieces = [o for o in objects if o["objectType"] == piece_type(kind)]
    if cond.relation == "sliced":
        return bool(pieces)
    things = pieces or [o for o in objects if o["objectType"] == kind]
    if cond.relation == "cooked":
        return any(o.get("isCooked") or o.get("temperature") == "Hot" for o in things)
    target = proxies.get(cond.target or "", cond.target)
    inside = any(any(p.split("|")[0] == target for p in (o.get("parentReceptacles") or [])) for o in things)
    return inside if cond.relation in ("in", "on") else not inside


def open_controller(header: dict, backend: str = "ai2thor") -> Any:
    """A controller initialised from the export header: AI2-THOR's, or the fake for tests."""
    options = dict(header["controller"])
    if backend == "fake":
        from heron.executors.fake_thor import FakeController

        return FakeController(**options)
    if backend != "ai2thor":
        raise ExecutorError(f"unknown controller backend {backend!r}; available: ai2thor, fake")
    try:
        from ai2thor.controller import Controller
    except ModuleNotFoundError:
        raise ExecutorError(
            "AI2-THOR is not installed: pip install 'heron-hrc[ai2thor]' (or pip install ai2thor); "
            "its first start downloads the Unity build. Without it, check with HERON's stand-in "
            "(--controller fake for replay-thor and export --run, --thor fake for simulate)"
        ) from None
    return Controller(**options)
