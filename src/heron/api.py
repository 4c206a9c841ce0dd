"""The Python API: one entry function per stage, mirrored by the CLI."""

from __future__ import annotations

from pathlib import Path

from heron.agents import Team, default_team, load_team
from heron.errors import GraphError
from heron.estimate import Estimate
from heron.estimate.physics import PhysicsEstimator
from heron.io import read_data_file
from heron.model import Frozen
from heron.problem import Problem, Schedule
from heron.scene import Scene, load_scene
from heron.schedule import solve
from heron.tasks import TaskGraph


class Plan(Frozen):
    """A task graph, its estimate, and the schedule computed from it."""

    scene: str
    graph: TaskGraph
    estimate: Estimate
    schedule: Schedule

    @property
    def problem(self) -> Problem:
        return self.estimate.problem

    def to_dict(self) -> dict:
        return {"scene": self.scene, **self.graph.to_paper_json(), "schedule": self.schedule.to_dict()}


def load_graph(path: str | Path) -> TaskGraph:
    """Read a task graph in the paper's decomposition format."""
    try:
        return TaskGraph.from_paper_json(read_data_file(path))
    except GraphError as exc:
        raise GraphError(f"{path}: {exc}") from None


def estimate(
    graph: TaskGraph, scene: Scene | str, team: Team | None = None, work_area: str | None = None
) -> Estimate:
    """Ground the graph in the scene and estimate durations, capability and travel."""
    scene = load_scene(scene) if isinstance(scene, str | Path) else scene
    return PhysicsEstimator(work_area=work_area).estimate(graph.reduced(), scene, team or default_team())


def plan_graph(
    graph: TaskGraph | str | Path,
    scene: Scene | str = "FloorPlan1",
    team: Team | str | Path | None = None,
    solver: str = "cpsat",
    time_limit: float = 10.0,
    work_area: str | None = None,
) -> Plan:
    """Estimate and schedule a task graph in a scene: the whole pipeline after decomposition."""
    graph = graph if isinstance(graph, TaskGraph) else load_graph(graph)
    scene = load_scene(scene) if isinstance(scene, str | Path) else scene
    team = load_team(team) if isinstance(team, str | Path) else team
    est = estimate(graph, scene, team, work_area)
    schedule = solve(est.problem, solver=solver, time_limit=time_limit)
    return Plan(scene=scene.name, graph=graph.reduced(), estimate=est, schedule=schedule)


def benchmark_task(name: str) -> dict:
    """One of the paper's benchmark tasks from `data/benchmarks/paper.yaml`."""
    from heron.data_tables import data_table
    from heron.errors import HeronError

    tasks = data_table("benchmarks/paper.yaml")["tasks"]
    if name not in tasks:
        raise HeronError(f"unknown benchmark task {name!r}; known: {', '.join(tasks)}")
    return tasks[name]


def benchmark_scene(name: str) -> Scene:
    """The scene of a benchmark task, with its proxies relabelled."""
    from heron.scene import relabel

    task = benchmark_task(name)
    scene = load_scene(task["scene"])
    proxies = task.get("proxies") or {}
    return relabel(scene, proxies, name=f"{scene.name}:{name}") if proxies else scene
