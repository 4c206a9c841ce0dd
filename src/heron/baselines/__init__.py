"""The methods compared in the paper's Table 1, as planning policies over one Session.

These re-implement each method's *planning policy* as its paper describes it, on the
same decomposition, scene, human model and ground truth as HERON; they are not the
original LLM code of SMART-LLM, LiP-LLM or LLaMAR.
"""

from __future__ import annotations

from dataclasses import dataclass

from heron.errors import HeronError
from heron.session import SessionConfig

#: A name in the estimator registry (`heron.estimate.ESTIMATORS`).
EstimatorKind = str


@dataclass(frozen=True)
class Method:
    """A policy: how it estimates, which scheduler, when it re-plans, how it executes.

    Every method's Session has the same duration learner and starts from the same
    priors (the calibration store's, or the defaults): what differs is whether it ever
    re-plans with what it learns. Only the oracle does not learn: it knows the truth.
    """

    name: str
    config: SessionConfig
    estimator: EstimatorKind = "physics"
    step_replan: bool = False
    knows_future: bool = False
    learns: bool = True
    knows: str = ""
    replans: str = ""
    description: str = ""


_STATIC = ()
METHODS: dict[str, Method] = {
    "heron": Method(
        "heron",
        SessionConfig(),
        knows="physics estimates, learned durations (online and stored)",
        replans="xi1 deviation > epsilon (a person's report, any agent's completion), pause, goal change",
        description="CP-SAT on physics x learned durations, verifier and re-planning",
    ),
    "heron-stable": Method(
        "heron-stable",
        SessionConfig(stability=True),
        knows="physics estimates, learned durations (online and stored)",
        replans="as heron; each re-plan keeps each person's plan close to the last one",
        description="HERON with the stability objective: re-plans keep each person's plan within 2 % / 3 s",
    ),
    "smart-llm": Method(
        "smart-llm",
        SessionConfig(
            solver="capability", replan_on=_STATIC, goal_changes="ignore", learn_online=False, retime=False
        ),
        knows="physics capability and estimates, stored durations at t = 0",
        replans="never (ignores a goal change: the trial then fails)",
        description="capability-based allocation, static per-agent lists, a task starts when its "
        "predecessors are done (SMART-LLM's threads joined on predecessors)",
    ),
    "lip-llm": Method(
        "lip-llm",
        SessionConfig(
            solver="layered-lp",
            execution="time",
            replan_on=_STATIC,
            goal_changes="ignore",
            learn_online=False,
            retime=False,
        ),
        knows="physics capability and estimates, stored durations at t = 0",
        replans="never (ignores a goal change: the trial then fails)",
        description="LP allocation layer by layer, static, time-triggered",
    ),
    "llamar": Method(
        "llamar",
        SessionConfig(
            solver="greedy", solver_options={"lp_bound": False}, replan_on=("goal_change", "decline")
        ),
        step_replan=True,
        knows="physics estimates, learned durations (online and stored)",
        replans="after every step, and on a goal change",
        description="greedy step-wise allocation re-decided after every step, no optimiser",
    ),
    "heron-wo-pllm": Method(
        "heron-wo-pllm",
        SessionConfig(),
        estimator="commonsense",
        knows="common-sense capability rules (knife, heat); uniform 10 s, no travel, no reach; "
        "learned durations",
        replans="as HERON",
        description="HERON without physics reasoning: capability rules, uniform times, no travel or reach",
    ),
    "heron-wo-milp": Method(
        "heron-wo-milp",
        SessionConfig(solver="fifo", solver_options={"lp_bound": False}),
        knows="as HERON",
        replans="as HERON",
        description="FIFO scheduling instead of the optimiser",
    ),
    "oracle": Method(
        "oracle",
        SessionConfig(),
        estimator="truth",
        knows_future=True,
        learns=False,
        knows="the whole realised trial: true durations, each kappa, the pauses, the final goal",
        replans="never: its plan places each known pause on the person's k-th task (CP-SAT); "
        "unless that is proven optimal, also re-planning at the pause, best realised",
        description="HERON's optimiser given the realised trial in advance",
    ),
}


def get_method(name: str) -> Method:
    if name not in METHODS:
        raise HeronError(f"unknown method {name!r}; available: {', '.join(METHODS)}")
    return METHODS[name]
