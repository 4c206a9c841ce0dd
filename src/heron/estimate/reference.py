"""Estimators for comparison: the ground truth itself, and common-sense defaults.

`TruthEstimator` is what a clairvoyant planner would know: the paper's Table 3
reference durations for pickup, put on/in, open and close, physics for the rest, each
human's true speed multiplier, physics capability and travel. The simulator runs on
the same numbers. `CommonSenseEstimator` is the "w/o physics-guided LLM" ablation:
every task doable by every agent, uniform durations, no travel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from heron.agents import Team
from heron.data_tables import data_table
from heron.estimate import Estimate, Note
from heron.estimate.physics import PhysicsEstimator
from heron.problem import ProblemTask
from heron.scene import Scene
from heron.tasks import TaskGraph


def reference_seconds(verb: str) -> float | None:
    """Table 3's average for a verb, or None where the table has none."""
    value = data_table("reference_durations.yaml").get(verb)
    return None if value is None else float(value)


@dataclass
class TruthEstimator:
    """True durations and capability; humans scaled by their true multiplier `kappa`."""

    kappa: dict[str, float] = field(default_factory=dict)

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        physics = PhysicsEstimator().estimate(graph, scene, team)
        tasks = []
        for ptask in physics.problem.tasks:
            ref = reference_seconds(graph.get(ptask.id).verb)
            durations = {
                a: round((ref if ref is not None else d) * self.kappa.get(a, 1.0), 3)
                for a, d in ptask.duration.items()
            }
            tasks.append(ptask.replace(duration=durations))
        return physics.replace(problem=physics.problem.replace(tasks=tuple(tasks)))


@dataclass
class CommonSenseEstimator:
    """Everyone can do everything, every task takes `seconds`, nobody travels."""

    seconds: float = 10.0

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        physics = PhysicsEstimator().estimate(graph, scene, team)
        ids = [a.id for a in team.agents]
        tasks = tuple(
            ProblemTask(id=t.id, duration=dict.fromkeys(ids, self.seconds), location=t.location)
            for t in physics.problem.tasks
        )
        notes = tuple(
            Note(task=t.id, agent=a, capable=True, reason="common-sense default", seconds=self.seconds)
            for t in tasks
            for a in ids
        )
        problem = physics.problem.replace(tasks=tasks, travel={})
        return physics.replace(problem=problem, notes=notes)
