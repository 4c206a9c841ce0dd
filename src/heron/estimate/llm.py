"""The physics-guided LLM estimator (the paper's second LLM role), checked by physics.

The prompt (`data/prompts/estimate.txt`) follows the paper's Appendix E in our own
words; the answer keeps its format `{"capability", "mani_time", "nav_time"}`.
What HERON trusts: the capability safety table (knife and stove work stay human,
whatever the model says) and the arm's reach come from physics; the model's
manipulation time is used where it lies within a plausible band of the physics
estimate, otherwise it is flagged and the physics value is used. Travel between
tasks always comes from the navigation model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from heron.agents import Team
from heron.decompose.llm import prompt_template, scene_json
from heron.estimate import Estimate, Note
from heron.estimate.physics import PhysicsEstimator, capability_rule
from heron.llm import ChatClient, LLMClient, ask_with_repair
from heron.scene import Scene
from heron.tasks import TaskGraph

SCHEMA = {
    "type": "object",
    "properties": {
        "capability": {"type": "object"},
        "mani_time": {"type": "object"},
        "nav_time": {"type": "object"},
    },
    "required": ["capability", "mani_time"],
}


def _shape_problems(answer: object, tasks: list[str]) -> list[str]:
    if not isinstance(answer, dict):
        return ["the answer must be a JSON object with capability, mani_time and nav_time"]
    out = []
    cap, mani = answer.get("capability"), answer.get("mani_time")
    if not isinstance(cap, dict) or not isinstance(mani, dict):
        return ['"capability" and "mani_time" must be objects keyed by sub-task']
    for t in tasks:
        if t not in mani or not isinstance(mani[t], int | float) or mani[t] < 0:
            out.append(f"mani_time for {t!r} is missing or not a non-negative number")
        if not isinstance(cap.get(t), dict):
            out.append(f"capability for {t!r} is missing")
    return out


@dataclass
class LLMEstimator:
    """Estimates from an LLM, accepted only within `band` x the physics manipulation time."""

    model: str
    client: ChatClient | None = None
    work_area: str | None = None
    band: tuple[float, float] = (1 / 3, 3.0)
    notes: list[str] = field(default_factory=list)

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        physics = PhysicsEstimator(work_area=self.work_area).estimate(graph, scene, team)
        answer = self._ask(graph, scene, team)
        if answer is None:
            return physics
        cap, mani = answer["capability"], answer["mani_time"]
        notes: list[Note] = []
        tasks = []
        by_key = {(n.task, n.agent): n for n in physics.notes}
        for ptask in physics.problem.tasks:
            subtask = graph.get(ptask.id)
            durations: dict[str, float] = {}
            for agent in team.agents:
                note = by_key[(ptask.id, agent.id)]
                said = cap.get(ptask.id, {}).get(agent.kind, 1)
                rule = capability_rule(subtask, agent)
                if rule:
                    reason = f"rule: {rule}" + (" (the LLM said it could; overruled)" if said else "")
                    notes.append(note.replace(capable=False, reason=reason, seconds=None, parts=()))
                    continue
                if not note.capable:
                    extra = " (the LLM said it could; physics overrules)" if said else ""
                    notes.append(note.replace(reason=note.reason + extra))
                    continue
                if not said:
                    notes.append(
                        note.replace(capable=False, reason="LLM: judged not capable", seconds=None, parts=())
                    )
                    continue
                carry = sum(s for label, s in note.parts if label.startswith("carry"))
                own = (note.seconds or 0.0) - carry
                llm_time = float(mani[ptask.id])
                flag = self._implausible(llm_time, own, carry, ptask.unattended)
                if flag is not None:
                    self.notes.append(f"{ptask.id} on {agent.id}: {flag}")
                    notes.append(note.replace(reason=note.reason + "; " + flag))
                    durations[agent.id] = round(note.seconds or 0.0, 3)
                    continue
                seconds = llm_time + carry
                notes.append(
                    note.replace(
                        reason="LLM estimate within the physics band",
                        seconds=seconds,
                        parts=(("LLM mani_time", llm_time), ("carry (physics)", carry)),
                    )
                )
                durations[agent.id] = round(seconds, 3)
            if not durations:  # the model ruled everyone out: fall back to what physics allows
                durations = dict(ptask.duration)
                self.notes.append(f"{ptask.id}: the LLM left no capable agent; physics capability used")
            tasks.append(ptask.replace(duration=durations))
        return physics.replace(problem=physics.problem.replace(tasks=tuple(tasks)), notes=tuple(notes))

    def _implausible(self, llm_time: float, own: float, carry: float, unattended: float) -> str | None:
        """Why the LLM's time is not used (physics is), or None: outside the band around
        physics, or shorter than the cooking that runs on its own (`unattended`)."""
        lo, hi = self.band
        if own > 0 and not lo * own <= llm_time <= hi * own:
            band = f"{lo:.2f}-{hi:.1f} x physics {own:.2f} s"
            return f"LLM mani_time {llm_time:.2f} s is outside {band}; physics used"
        if llm_time + carry < unattended:
            cooking = f"the {unattended:.0f} s of cooking"
            return f"LLM mani_time {llm_time:.2f} s is shorter than {cooking}; physics used"
        return None

    def _ask(self, graph: TaskGraph, scene: Scene, team: Team) -> dict | None:
        client = self.client or LLMClient(model=self.model)
        robot = next((a for a in team.agents if a.kind == "robot"), None)
        base, arm = (robot.base, robot.arm) if robot else (None, None)
        spec = {
            "v": base.max_linear_velocity if base else "-",
            "a": base.linear_acceleration if base else "-",
            "w": base.max_angular_velocity if base else "-",
            "nav_overhead": base.navigation_overhead if base else "-",
            "reach": arm.max_reach if arm else "-",
            "g_open": arm.gripper_open_time if arm else "-",
            "g_close": arm.gripper_close_time if arm else "-",
            "mani_overhead": arm.manipulation_overhead if arm else "-",
        }
        tasks = "\n".join(f"- {t}" for t in graph.ids())
        prompt = prompt_template("estimate.txt").substitute(scene=scene_json(scene), tasks=tasks, **spec)
        ids = graph.ids()
        answer, problems, _ = ask_with_repair(
            client,
            prompt,
            SCHEMA,
            "estimate",
            lambda a: (a, _shape_problems(a, ids)),
        )
        if answer is not None:
            return answer
        self.notes.append(f"LLM estimate unusable ({'; '.join(problems)}); physics estimates used")
        return None
