"""The default estimator: durations and capability computed from physics, not guessed.

For each (sub-task, agent) it walks the verb's phases (`data/physics.yaml`):
manipulation at a place (overhead + end-effector travel / speed + fine-tuning +
gripper actuations + process time for a robot; hand times for a person), carrying
between the task's start and end location (navigation on the reachable grid), and
cooking (`data/cooking_times.yaml`). Capability is physics (the arm's reach) plus the
rules of `data/capability_rules.yaml`. Travel between tasks goes into the Problem.

Cooking is unattended: a Heat/Boil task's cooking time is its `unattended` part, so the
person who starts it (both presses of the verb, taken at the start: the appliance's
timer ends the process) is free while the pot boils; the appliance stays held.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import networkx as nx

from heron.agents import AgentSpec, Team
from heron.data_tables import data_table
from heron.errors import SceneError
from heron.estimate import Estimate, Note
from heron.estimate.navigation import OFF_GRID_LIMIT, NavGrid, nav_grid, navigation_time
from heron.grounding import Grounding, ground_graph, work_area_object
from heron.problem import AgentTravel, Problem, ProblemAgent, ProblemTask
from heron.scene import Scene, SceneObject
from heron.tasks import SubTask, TaskGraph
from heron.world import World

#: Tasks that hold an appliance or the one knife for their whole duration.
_RESOURCE_VERBS = {"heat", "boil", "slice"}


def cooking_seconds(task: SubTask, contents: frozenset[str] = frozenset()) -> tuple[float, str]:
    """Process time of a Heat/Boil task, or of the appliance a toggle_on switches on, from
    the data table, with the row's note.

    `contents`: what was put in the heated object (or the appliance) before (a pot with
    chicken stews long; a toaster toasts the bread in it).
    """
    for row in data_table("cooking_times.yaml"):
        if row["verb"] != task.verb:
            continue
        if "contains" in row and row["contains"] not in contents:
            continue
        if row["object"] in ("*", task.obj) and row["by"] in ("*", task.target):
            return float(row["seconds"]), str(row.get("note", ""))
    return 0.0, "no cooking time known"


def capability_rule(task: SubTask, agent: AgentSpec) -> str | None:
    """The reason a data rule forbids `agent` this task, or None when allowed."""
    for rule in data_table("capability_rules.yaml"):
        if task.verb not in rule.get("verbs", [task.verb]):
            continue
        if agent.kind not in rule.get("kinds", [agent.kind]):
            continue
        objects = rule.get("objects")
        if objects is not None and task.obj not in objects and task.target not in objects:
            continue
        return None if rule.get("allowed", True) else str(rule["reason"])
    return None


@dataclass
class _Place:
    """Where an agent stands to work on an object, and how far its hand must go."""

    obj: SceneObject
    grid_index: int
    base_distance: float  # floor distance from the standing point to the object


#: Estimates already made in this process, by (scene object, work area, graph, team).
_ESTIMATES: OrderedDict[tuple, tuple[Scene, Estimate]] = OrderedDict()
_ESTIMATES_SIZE = 128


@dataclass
class PhysicsEstimator:
    """Deterministic physics estimates; `work_area` overrides the default CounterTop."""

    work_area: str | None = None
    tables: dict[str, Any] = field(default_factory=lambda: data_table("physics.yaml"))

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        """The estimate (remembered per process for the default tables: a benchmark asks for
        the same graph, kitchen and team in every trial, twice: planner and ground truth)."""
        if self.tables is not data_table("physics.yaml"):
            return self._estimate(graph, scene, team)
        key = (id(scene), self.work_area, graph.model_dump_json(), team.model_dump_json())
        hit = _ESTIMATES.get(key)
        if hit is not None and hit[0] is scene:
            _ESTIMATES.move_to_end(key)
            return hit[1]
        est = self._estimate(graph, scene, team)
        _ESTIMATES[key] = (scene, est)
        while len(_ESTIMATES) > _ESTIMATES_SIZE:
            _ESTIMATES.popitem(last=False)
        return est

    def _estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        grid = nav_grid(scene)
        wa = work_area_object(scene, self.work_area)
        grounding = ground_graph(graph, scene, wa.id)
        places: dict[str, _Place] = {}

        def place(obj_id: str) -> _Place:
            if obj_id not in places:
                obj = scene.get(obj_id)
                idx, dist = grid.nearest(obj.position.x, obj.position.z)
                if dist > OFF_GRID_LIMIT:
                    raise SceneError(
                        f"{obj.id} ({obj.type}) in scene {scene.name} is {dist:.1f} m from the nearest "
                        f"reachable floor point the agents can walk to (at most {OFF_GRID_LIMIT:g} m in "
                        "AI2-THOR's kitchens): check its position and the scene's reachable_positions"
                    )
                places[obj_id] = _Place(obj, idx, dist)
            return places[obj_id]

        notes: list[Note] = []
        tasks: list[ProblemTask] = []
        digraph = graph.digraph()
        start = World.initial(scene, wa.id)
        for task in graph.tasks:
            g = grounding[task.id]
            durations: dict[str, float] = {}
            earlier = [graph.get(a) for a in nx.ancestors(digraph, task.id)]
            contents = _contents(task, earlier, start)
            for agent in team.agents:
                note = self._task_note(task, g, agent, place, grid, contents)
                notes.append(note)
                if note.capable and note.seconds is not None:
                    durations[agent.id] = round(note.seconds, 3)
            resources = self._resources(task, g)
            location: str | tuple[str, str] = g.start if g.start == g.end else (g.start, g.end)
            cooks = any(step["phase"] == "cook" for step in self.tables["verbs"][task.verb])
            cook = cooking_seconds(task, contents)[0] if cooks and durations else 0.0
            tasks.append(
                ProblemTask(
                    id=task.id, duration=durations, location=location, resources=resources, unattended=cook
                )
            )
        locations = sorted({g.start for g in grounding.values()} | {g.end for g in grounding.values()})
        travel = {a.id: self._travel(a, locations, place, grid) for a in team.agents}
        problem = Problem(
            agents=tuple(ProblemAgent(id=a.id, kind=a.kind) for a in team.agents),
            tasks=tuple(tasks),
            deps=graph.deps,
            travel=travel,
        )
        return Estimate(
            problem=problem,
            notes=tuple(notes),
            work_area=wa.id,
            locations={tid: (g.start, g.end) for tid, g in grounding.items()},
        )

    @staticmethod
    def _resources(task: SubTask, g: Grounding) -> tuple[str, ...]:
        if task.verb in ("heat", "boil") and g.target:
            return (g.target,)
        if task.verb == "slice":
            return ("Knife",)
        return ()

    def _travel(self, agent: AgentSpec, locations: list[str], place, grid: NavGrid) -> AgentTravel:
        start = grid.start_index
        from_start = {}
        between = []
        for dest in locations:
            p = place(dest)
            d, rot = grid.leg(start, p.grid_index, None, _xz(p.obj))
            from_start[dest] = round(navigation_time(agent.base, d, rot), 3)
            for origin in locations:
                if origin == dest:
                    continue
                o = place(origin)
                d, rot = grid.leg(o.grid_index, p.grid_index, _xz(o.obj), _xz(p.obj))
                t = round(navigation_time(agent.base, d, rot), 3)
                if t > 0:
                    between.append((origin, dest, t))
        return AgentTravel(from_start=from_start, between=tuple(between))

    def _task_note(
        self, task: SubTask, g: Grounding, agent: AgentSpec, place, grid: NavGrid, contents: frozenset[str]
    ) -> Note:
        forbidden = capability_rule(task, agent)
        if forbidden:
            return Note(task=task.id, agent=agent.id, capable=False, reason=f"rule: {forbidden}")
        parts: list[tuple[str, float]] = []
        for step in self.tables["verbs"][task.verb]:
            phase = step["phase"]
            if phase == "carry":
                if g.start != g.end:
                    a, b = place(g.start), place(g.end)
                    d, rot = grid.leg(a.grid_index, b.grid_index, _xz(a.obj), _xz(b.obj))
                    parts.append(
                        (f"carry {d:.2f} m, turn {rot:.0f} deg", navigation_time(agent.base, d, rot))
                    )
                continue
            if phase == "cook":
                seconds, why = cooking_seconds(task, contents)
                if seconds > 0 or task.verb in ("heat", "boil"):
                    parts.append((f"cooking ({why})", seconds))
                continue
            at = g.start if step["at"] == "start" else g.end
            # Grasping a thing where it lies is done on the thing, not on the receptacle holding it.
            target = place(g.obj if (phase == "grasp" and at == g.start and task.verb == "pickup") else at)
            seconds, problem = self._phase(phase, target, agent)
            if problem:
                return Note(task=task.id, agent=agent.id, capable=False, reason=f"physics: {problem}")
            parts.append((f"{phase} at {target.obj.type}", seconds))
        total = sum(s for _, s in parts)
        within = "within reach" if agent.kind == "robot" else "a person can do it"
        return Note(
            task=task.id,
            agent=agent.id,
            capable=True,
            reason=f"no rule forbids it; {within}",
            seconds=total,
            parts=tuple((label, round(s, 3)) for label, s in parts),
        )

    def _phase(self, phase: str, p: _Place, agent: AgentSpec) -> tuple[float, str | None]:
        """Seconds of one manipulation phase, or a reason the agent cannot do it."""
        if agent.kind == "human" or agent.arm is None:
            seconds = agent.hand_times.get(phase, self.tables["human_phases"][phase])
            return float(seconds), None
        arm = agent.arm
        spec = self.tables["robot_phases"][phase]
        fixture = p.obj.type in self.tables["large_fixtures"]
        horizontal = max(0.0, p.base_distance - arm.mount_forward)
        if fixture:
            horizontal = min(horizontal, float(self.tables["fixture_arm_travel"]))
        vertical = p.obj.position.y - arm.mount_height
        if not fixture and arm.reach_check != "none":
            reach = horizontal if arm.reach_check == "horizontal" else math.hypot(horizontal, vertical)
            if reach > arm.max_reach + 1e-9:
                return 0.0, (
                    f"{p.obj.id} is {reach:.2f} m from the arm where the base can stand "
                    f"(max reach {arm.max_reach:.2f} m, {arm.reach_check} check)"
                )
        approach = max(horizontal - float(self.tables["ready_offset"]), float(self.tables["min_arm_travel"]))
        travel = 2.0 * approach
        seconds = travel / arm.end_effector_speed
        seconds += arm.manipulation_overhead if spec["overhead"] else 0.0
        seconds += arm.fine_tuning_time if spec["fine_tuning"] else 0.0
        seconds += (
            spec["gripper_open"] * arm.gripper_open_time + spec["gripper_close"] * arm.gripper_close_time
        )
        seconds += float(spec["process"])
        return seconds, None


def _contents(task: SubTask, earlier: list[SubTask], start: World) -> frozenset[str]:
    """What is in the task's object when it starts: what the kitchen had in it (the mug
    standing in FloorPlan19's coffee machine) and an earlier task did not take out, plus
    what earlier tasks put in. Counting only the puts made a machine that already held
    the mug brew for 0 s."""
    moved = {t.obj for t in earlier if t.verb in ("pickup", "put_in", "put_on")}
    put = {t.obj for t in earlier if t.verb == "put_in" and t.target == task.obj}
    there = {k for k, v in start.where.items() if v == task.obj and k != task.obj}
    return frozenset((there - moved) | put)


def _xz(obj: SceneObject) -> tuple[float, float]:
    return (obj.position.x, obj.position.z)
