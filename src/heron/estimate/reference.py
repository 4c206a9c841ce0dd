"""Estimators for comparison: the ground truth itself, and common-sense defaults.

`TruthEstimator` is what a clairvoyant planner would know: the paper's Table 3
reference durations for pickup, put on/in, open and close, physics for the rest, each
human's true speed multiplier, physics capability and travel. The simulator runs on
the same numbers. `CommonSenseEstimator` is the "w/o physics-guided LLM" ablation: the
common-sense capability rules of `data/capability_rules.yaml` (knife work and heat
stay with people) but no physics: uniform durations, no travel, no reach limit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from heron.agents import Team
from heron.data_tables import data_table
from heron.estimate import Estimate, Note
from heron.estimate.physics import PhysicsEstimator, capability_rule
from heron.scene import Scene
from heron.tasks import TaskGraph


def reference_seconds(verb: str) -> float | None:
    """Table 3's average for a verb, or None where the table has none."""
    value = data_table("reference_durations.yaml").get(verb)
    return None if value is None else float(value)


@dataclass
class TruthEstimator:
    """True durations and capability; humans scaled by their true multiplier `kappa`.

    Pauses are not durations: the oracle plans them with `heron.schedule.known_pauses`.
    """

    kappa: dict[str, float] = field(default_factory=dict)

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        physics = PhysicsEstimator().estimate(graph, scene, team)
        tasks = []
        for ptask in physics.problem.tasks:
            ref = reference_seconds(graph.get(ptask.id).verb)
            durations = {
                a: ptask.scaled(a, self.kappa.get(a, 1.0), ref if ref is not None else d)
                for a, d in ptask.duration.items()
            }
            tasks.append(ptask.replace(duration=durations))
        problem = physics.problem.replace(tasks=tuple(tasks))
        return physics.replace(problem=problem)


@dataclass
class CommonSenseEstimator:
    """The capability rules only: every other task doable by anyone, `seconds` each, no travel,
    no unattended process time (a microwave's 60 s are not known, so not left to run)."""

    seconds: float = 10.0

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        physics = PhysicsEstimator().estimate(graph, scene, team)
        tasks, notes = [], []
        for t in physics.problem.tasks:
            durations = {}
            for agent in team.agents:
                rule = capability_rule(graph.get(t.id), agent)
                reason = rule or "common-sense default"
                notes.append(Note(task=t.id, agent=agent.id, capable=rule is None, reason=reason))
                if rule is None:
                    durations[agent.id] = self.seconds
            # Without physics it knows no process times either: the agent stays for all of it.
            tasks.append(t.replace(duration=durations, unattended=0.0))
        problem = physics.problem.replace(tasks=tuple(tasks), travel={})
        return physics.replace(problem=problem, notes=tuple(notes))
