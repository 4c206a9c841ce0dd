"""Schedulers: a small protocol, a registry by name, and one entry function `solve`."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from heron.errors import SolverError
from heron.problem import Problem, Schedule, check_schedule


class Scheduler(Protocol):
    """Turns a Problem into a Schedule within `time_limit` seconds; never hangs."""

    name: str

    def solve(self, problem: Problem, time_limit: float = 10.0, hint: Schedule | None = None) -> Schedule: ...


_REGISTRY: dict[str, Callable[[], Scheduler]] = {}


def register(name: str, factory: Callable[[], Scheduler]) -> None:
    """Make a scheduler available by name (`heron solve --solver NAME`)."""
    _REGISTRY[name] = factory


def solver_names() -> list[str]:
    _load_builtin()
    return list(_REGISTRY)


def get_scheduler(name: str) -> Scheduler:
    _load_builtin()
    if name not in _REGISTRY:
        raise SolverError(f"unknown solver {name!r}; available: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]()


def solve(
    problem: Problem, solver: str = "cpsat", time_limit: float = 10.0, hint: Schedule | None = None
) -> Schedule:
    """Schedule `problem` with the named solver and check the answer with the validator."""
    if time_limit <= 0:
        raise SolverError(f"time limit must be positive, got {time_limit}")
    schedule = get_scheduler(solver).solve(problem, time_limit=time_limit, hint=hint)
    return check_schedule(problem, schedule)


def _load_builtin() -> None:
    if _REGISTRY:
        return
    from heron.schedule.cpsat import CpSatScheduler
    from heron.schedule.greedy import GreedyScheduler
    from heron.schedule.milp import MilpScheduler

    register("cpsat", CpSatScheduler)
    register("milp", MilpScheduler)
    register("greedy", lambda: GreedyScheduler(fifo=False))
    register("fifo", lambda: GreedyScheduler(fifo=True))
    from heron.baselines.policies import CapabilityScheduler, LayeredLpScheduler

    register("capability", CapabilityScheduler)
    register("layered-lp", LayeredLpScheduler)
