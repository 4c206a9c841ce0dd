"""Schedulers: a small protocol, a registry by name, and one entry function `solve`."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any, Protocol

from heron.errors import SolverError
from heron.problem import Problem, Schedule, check_schedule
from heron.registry import Entry, Registry


class Scheduler(Protocol):
    """Turns a Problem into a Schedule within `time_limit` seconds; never hangs."""

    @property
    def name(self) -> str: ...

    def solve(self, problem: Problem, time_limit: float = 10.0, hint: Schedule | None = None) -> Schedule: ...


#: Every scheduler by name (`heron solve --solver NAME`); plug-ins: `register()` or the
#: `heron.schedulers` entry-point group.
SCHEDULERS: Registry[Scheduler] = Registry(
    "solver",
    {
        "cpsat": Entry(
            "heron.schedule.cpsat:CpSatScheduler", reproducible={"workers": 1, "deterministic": True}
        ),
        "milp": "heron.schedule.milp:MilpScheduler",
        "greedy": Entry("heron.schedule.greedy:GreedyScheduler", {"fifo": False}),
        "fifo": Entry("heron.schedule.greedy:GreedyScheduler", {"fifo": True}),
        "capability": "heron.schedule.baselines:CapabilityScheduler",
        "layered-lp": "heron.schedule.baselines:LayeredLpScheduler",
    },
    group="heron.schedulers",
    error=SolverError,
)


def register(name: str, factory: str | Callable[..., Scheduler], **options: Any) -> None:
    """Make a scheduler available by name (`heron solve --solver NAME`)."""
    SCHEDULERS.register(name, factory, **options)


def solver_names() -> list[str]:
    return SCHEDULERS.names()


def get_scheduler(name: str, reproducible: bool = False, **options: Any) -> Scheduler:
    """A new scheduler `name`; `reproducible` adds the options that make its answer load-independent."""
    return SCHEDULERS.create(name, reproducible=reproducible, **options)


def solve(
    problem: Problem,
    solver: str | Scheduler = "cpsat",
    time_limit: float = 10.0,
    hint: Schedule | None = None,
    options: Mapping[str, Any] | None = None,
    reproducible: bool = False,
) -> Schedule:
    """Schedule `problem` with the named solver (or a Scheduler object) and check the answer.

    `time_limit` holds for the whole call: loading the solver and validating the answer
    (about 15 us a task) come out of it, the solver gets the rest. Not when `reproducible`:
    the limit is then a deterministic budget (CP-SAT's deterministic time) and must not
    shrink by the wall time of loading the solver, which the first call of a process pays.
    """
    t0 = time.perf_counter()
    if time_limit <= 0:
        raise SolverError(f"time limit must be positive, got {time_limit}")
    scheduler = _scheduler(solver, reproducible, options)
    left = time_limit - (time.perf_counter() - t0) - (0.002 + 1.5e-5 * len(problem.tasks))
    schedule = scheduler.solve(problem, time_limit=time_limit if reproducible else max(0.01, left), hint=hint)
    return check_schedule(problem, schedule)


def _scheduler(solver: str | Scheduler, reproducible: bool, options: Mapping[str, Any] | None) -> Scheduler:
    """The scheduler `solve` runs: one made from a registered name, or the object given."""
    if isinstance(solver, str):
        return get_scheduler(solver, reproducible=reproducible, **dict(options or {}))
    if not callable(getattr(solver, "solve", None)):
        raise SolverError(
            f"solver must be a registered name ({', '.join(solver_names())}) or an object with a "
            f"solve(problem, time_limit, hint) method, got {type(solver).__name__}"
        )
    if reproducible or options:
        raise SolverError(
            "reproducible and options apply to a solver named by string; "
            f"configure the {type(solver).__name__} object itself instead"
        )
    return solver

