"""The uncertain human: the paper's Algorithm 1 (Appendix C), seeded numpy only.

theta = (mu 1.0, sigma 0.1, m in [0.7, 1.3], p_pause 0.5, d in [5, 15] s, offset in
[0.3, 0.7] of the task, q_goal 1.0). A global speed multiplier kappa ~
TruncNorm(mu, sigma, [m_min, m_max]) is drawn once per trial; each human task then
takes kappa x its planned duration (1x with the calibration flag), at most one task
holds a pause, and in goal-change mode the goal changes once, when the first human
task ends. `HumanModel` hands these draws out task by task in the order Algorithm 1
consumes them, so the closed loop and `simulate_human` (Algorithm 1 as written) agree.

Two modes go beyond the paper (parameters in `data/human_behaviour.yaml`):
- decline: each task, when it comes up, is declined with a probability per verb, drawn
  from a stream of its own so Algorithm 1's draws stay the same;
- fatigue: the person slows by `fatigue_per_minute` per minute of accumulated work and
  recovers `recovery_per_minute` minutes of that load per minute of rest. The speed
  falls continuously within a task: with load L0 at the start, work W (kappa x the
  true duration) takes T = 60 a / f (exp(f W / 60) - 1) seconds, a = 1 + f L0, so
  d(progress)/dt = 1 / (1 + f L(t)) with L growing by a minute per minute of work.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
from pydantic import Field
from scipy.stats import truncnorm

from heron.data_tables import data_table
from heron.model import Frozen
from heron.registry import Registry

Mode = Literal["none", "pause", "goal_change", "decline", "fatigue"]
MODES: tuple[str, ...] = Mode.__args__  # type: ignore[attr-defined]


def _behaviour(key: str):
    return lambda: data_table("human_behaviour.yaml")[key]


class HumanParams(Frozen):
    mu: float = 1.0
    sigma: float = 0.1
    m_min: float = 0.7
    m_max: float = 1.3
    p_pause: float = 0.5
    d_min: float = 5.0
    d_max: float = 15.0
    q_goal: float = 1.0
    o_min: float = 0.3
    o_max: float = 0.7
    p_decline: dict[str, float] = Field(default_factory=_behaviour("p_decline"))
    decline_answer: Literal["drop", "keep"] = Field(default_factory=_behaviour("decline_answer"))
    fatigue_per_minute: float = Field(default_factory=_behaviour("fatigue_per_minute"), ge=0)
    recovery_per_minute: float = Field(default_factory=_behaviour("recovery_per_minute"), ge=0)


class TaskDraw(Frozen):
    """What happens to one human task: its true duration, a pause, a goal change after it."""

    base_duration: float
    pause_offset: float | None = None
    pause_duration: float = 0.0
    goal_change_after: bool = False

    @property
    def actual_duration(self) -> float:
        return self.base_duration + self.pause_duration


@dataclass
class HumanModel:
    """One simulated person. Draws happen lazily, in Algorithm 1's order."""

    rng: np.random.Generator
    mode: Mode = "none"
    #: Draws of the decline mode (a stream of its own; None: never declines).
    decline_rng: np.random.Generator | None = None
    params: HumanParams = field(default_factory=HumanParams)
    calibration: bool = False
    gen_async: bool = True
    kappa: float = 0.0
    index: int = 0
    pause_triggered: bool = False
    goal_triggered: bool = False
    offered: set[str] = field(default_factory=set)
    load: float = 0.0  # fatigue: minutes of accumulated work
    last_end: float | None = None

    def __post_init__(self) -> None:
        p = self.params
        a, b = (p.m_min - p.mu) / p.sigma, (p.m_max - p.mu) / p.sigma
        self.kappa = float(truncnorm.rvs(a, b, loc=p.mu, scale=p.sigma, random_state=self.rng))
        self.trigger_idx = 0 if (self.gen_async and self.mode == "goal_change") else -1
        self.p_pause_task = p.p_pause if (self.gen_async and self.mode == "pause") else 0.0
        self.q_goal_eff = p.q_goal if (self.gen_async and self.mode == "goal_change") else 0.0

    def declines(self, task: str, verb: str) -> bool:
        """Decline mode: does the person say "not me" to `task`? Asked once per task."""
        if self.mode != "decline" or self.decline_rng is None or task in self.offered:
            return False
        self.offered.add(task)
        p = self.params.p_decline.get(verb, 0.0)
        return p > 0 and float(self.decline_rng.uniform(0, 1)) < p

    def _fatigued(self, work: float, now: float | None) -> float:
        """Fatigue mode: seconds that `work` seconds of fresh effort take now (see the module doc)."""
        p = self.params
        f = p.fatigue_per_minute
        if now is not None and self.last_end is not None:
            self.load = max(0.0, self.load - p.recovery_per_minute * max(0.0, now - self.last_end) / 60)
        a = 1 + f * self.load
        seconds = work * a if f == 0 else 60 * a / f * math.expm1(f * work / 60)
        self.load += seconds / 60
        self.last_end = (now or 0.0) + seconds
        return seconds

    def next_task(self, planned_duration: float, now: float | None = None) -> TaskDraw:
        """The draw for the next human task (Algorithm 1, lines 23-45); `now` for fatigue."""
        p = self.params
        base = planned_duration if self.calibration else self.kappa * planned_duration
        if self.mode == "fatigue":
            base = self._fatigued(base, now)
        pause_offset, pause_dur = None, 0.0
        if self.mode == "pause" and not self.pause_triggered and self.rng.uniform(0, 1) < self.p_pause_task:
            self.pause_triggered = True
            pause_dur = float(self.rng.uniform(p.d_min, p.d_max))
            pause_offset = float(self.rng.uniform(p.o_min, p.o_max)) * base
        goal = False
        if (
            self.gen_async
            and self.mode == "goal_change"
            and not self.goal_triggered
            and self.index == self.trigger_idx
        ) and self.rng.uniform(0, 1) < self.q_goal_eff:
            self.goal_triggered = True
            goal = True
        self.index += 1
        return TaskDraw(
            base_duration=base, pause_offset=pause_offset, pause_duration=pause_dur, goal_change_after=goal
        )


def simulate_human(
    schedule: list[tuple[str, float, float]],
    rng: np.random.Generator,
    mode: Mode = "none",
    params: HumanParams | None = None,
    calibration: bool = False,
    gen_async: bool = True,
) -> list[dict]:
    """Algorithm 1 as written: the event log for a fixed human schedule (task, start, end)."""
    model = HumanModel(
        rng=rng, mode=mode, params=params or HumanParams(), calibration=calibration, gen_async=gen_async
    )
    events: list[dict] = []
    for task, start, end in sorted(schedule, key=lambda x: x[1]):
        draw = model.next_task(end - start)
        events.append({"type": "human_task_actual_start", "task": task, "time": start})
        if draw.pause_offset is not None:
            events.append(
                {
                    "type": "human_interrupt_pause",
                    "task": task,
                    "time": start + draw.pause_offset,
                    "duration": draw.pause_duration,
                }
            )
        actual_end = start + draw.actual_duration
        events.append(
            {
                "type": "human_task_actual_end",
                "task": task,
                "time": actual_end,
                "planned_start": start,
                "planned_end": end,
            }
        )
        if draw.goal_change_after:
            events.append({"type": "human_interrupt_goal_change", "task": task, "time": actual_end})
    return sorted(events, key=lambda e: e["time"])


def goal_change_utterance(dish: str) -> str | None:
    """What the simulated human says when changing their mind about `dish` (None: no line
    for it in `data/goal_changes.yaml`)."""
    line = data_table("goal_changes.yaml").get(dish)
    return None if line is None else str(line)


class HumanBehaviour(Protocol):
    """A simulated person, as the simulator drives one (`HumanModel` is the paper's)."""

    @property
    def kappa(self) -> float: ...

    @property
    def params(self) -> HumanParams: ...

    def next_task(self, planned_duration: float, now: float | None = None) -> TaskDraw: ...

    def declines(self, task: str, verb: str) -> bool: ...


#: Every human model by name; each factory takes (rng, mode, decline_rng, params).
HUMAN_MODELS: Registry[HumanBehaviour] = Registry(
    "human model", {"paper": "heron.human:HumanModel"}, group="heron.human_models"
)
