"""Estimators for comparison: the ground truth itself, and common-sense defaults.

`TruthEstimator` is what a clairvoyant planner would know: the paper's Table 3
reference durations for pickup, put on/in, open and close, physics for the rest, each
human's true speed multiplier, physics capability and travel. The simulator runs on
the same numbers. `CommonSenseEstimator` is the "w/o physics-guided LLM" ablation:
every task doable by every agent, uniform durations, no travel. `CalibratedEstimator`
scales each robot's estimates per verb by factors from one timed run of each verb
(`calibrate_robots`), HERON's robot calibration in the benchmark.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from heron.agents import Team
from heron.data_tables import data_table
from heron.estimate import Estimate, Estimator, Note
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


@dataclass
class CalibratedEstimator:
    """Another estimator's answer with each robot's time per verb scaled by a measured factor.

    `factors[(robot, verb)]` = measured / estimated seconds (`calibrate_robots`); verbs
    without a timed run keep the base estimate. Humans are never scaled here: their
    speed is learned during the session (it varies from person to person and day to day).
    """

    base: Estimator
    factors: dict[tuple[str, str], float]

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        est = self.base.estimate(graph, scene, team)
        robots = {a.id for a in team.agents if a.kind == "robot"}
        tasks = []
        for ptask in est.problem.tasks:
            verb = graph.get(ptask.id).verb
            durations = {
                a: round(d * self.factors.get((a, verb), 1.0), 3) if a in robots else d
                for a, d in ptask.duration.items()
            }
            tasks.append(ptask.replace(duration=durations))
        return est.replace(problem=est.problem.replace(tasks=tuple(tasks)))


def calibrate_robots(
    planned: Estimate,
    graph: TaskGraph,
    team: Team,
    measure: Callable[[str, str], float | None],
) -> dict[tuple[str, str], float]:
    """Per robot and verb: measured / planned seconds of the verb's first task in `graph`.

    `planned` is the uncalibrated estimate of `graph`. `measure(task, robot)` times one
    execution of the task's manipulation (travel not included) on the robot: in
    simulation the ground truth, on hardware a timed run before the session. One run
    per verb, as one calibrates a robot before working with it; the human is not
    calibrated.
    """
    factors: dict[tuple[str, str], float] = {}
    for robot in (a.id for a in team.agents if a.kind == "robot"):
        for ptask in planned.problem.tasks:
            verb = graph.get(ptask.id).verb
            seconds = ptask.duration.get(robot)
            if (robot, verb) in factors or not seconds:
                continue
            measured = measure(ptask.id, robot)
            if measured is not None:
                factors[robot, verb] = measured / seconds
    return factors
