"""Robot executors: what turns a scheduled sub-task into motion, behind one Protocol.

The console (`heron.server.live`) and the simulator (`heron.simulate`) hand every robot
task to a `RobotExecutor`: the agent id, the `SubTask`, its grounded locations (scene
object ids, `heron.grounding.Grounding`) and the planned seconds. The executor returns
an `ExecutionResult` saying whether the task was completed or failed (with a reason)
and how long it took; the Session treats a failure like any failed step.

The console awaits `execute` on its event loop; the SimPy simulator is synchronous and
calls `run_blocking`, which drives the coroutine to completion on a private loop.

Executors are found by name in a registry of lazy ``"module:attr"`` entries (so an
optional extra such as ``ai2thor`` is imported only when used); `register()` adds one,
and `get_executor` also accepts a ``"module:Class"`` spec directly.
"""

from __future__ import annotations

import asyncio
from collections.abc import Callable
from typing import Any, Literal, Protocol, runtime_checkable

from heron.errors import ExecutorError, closest_names
from heron.grounding import Grounding
from heron.model import Frozen
from heron.registry import Entry, Registry
from heron.tasks import SubTask


class ExecutionResult(Frozen):
    """The outcome of one robot task: completed, or failed with the reason the robot gave."""

    status: Literal["completed", "failed"]
    seconds: float
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "completed"

    @classmethod
    def completed(cls, seconds: float) -> ExecutionResult:
        return cls(status="completed", seconds=max(0.0, seconds))

    @classmethod
    def failed(cls, seconds: float, reason: str) -> ExecutionResult:
        return cls(status="failed", seconds=max(0.0, seconds), reason=reason or "no reason given")


@runtime_checkable
class RobotExecutor(Protocol):
    """What a robot bridge implements: do `task` as `agent`, return when done or failed.

    The console cancels the coroutine (`asyncio.CancelledError` inside it) when a goal
    change calls the task off: a bridge should stop the robot then and re-raise.

    A bridge may also define `async task_ended(agent, task) -> None`: the drivers call it
    when the task is over, its unattended process included (the pot has boiled), so what
    the bridge keeps going for the task stops then (`AI2ThorExecutor` switches the stove
    off, as the export does); it raises `ExecutorError` if it cannot."""

    async def execute(
        self, agent: str, task: SubTask, locations: Grounding, seconds: float
    ) -> ExecutionResult: ...


def run_blocking(
    executor: RobotExecutor, agent: str, task: SubTask, locations: Grounding, seconds: float
) -> ExecutionResult:
    """Synchronous adapter (for the SimPy simulator): run `execute` to completion."""
    result = asyncio.run(executor.execute(agent, task, locations, seconds))
    if not isinstance(result, ExecutionResult):
        raise ExecutorError(
            f"{type(executor).__name__}.execute returned {type(result).__name__}, not an ExecutionResult"
        )
    return result


def end_blocking(executor: RobotExecutor, agent: str, task: SubTask) -> None:
    """Synchronous adapter: tell the executor `task` is over (`task_ended`, if it has one)."""
    ended = getattr(executor, "task_ended", None)
    if ended is not None:
        asyncio.run(ended(agent, task))


EXECUTORS: Registry[RobotExecutor] = Registry(
    "executor",
    {
        "simulated": "heron.executors.simulated:SimulatedRobot",
        "ai2thor": Entry("heron.executors.ai2thor:AI2ThorExecutor", extra="ai2thor"),
    },
    group="heron.executors",
    error=ExecutorError,
)


def register(name: str, target: str | Callable[..., RobotExecutor], extra: str | None = None) -> None:
    """Make an executor available by name: a lazy ``"module:attr"`` string or a factory."""
    EXECUTORS.register(name, target, extra=extra)


def executor_names() -> list[str]:
    return EXECUTORS.names()


def get_executor(name: str, **kwargs: Any) -> RobotExecutor:
    """Build the executor registered as `name`, or the class named by a ``"module:Class"`` spec."""
    if name not in EXECUTORS and ":" in name:
        EXECUTORS.register(name, name, replace=True)
    elif name not in EXECUTORS:
        raise ExecutorError(
            f"unknown executor {name!r}; available: {closest_names(name, executor_names())} "
            "(or give 'module:Class')"
        )
    executor = EXECUTORS.create(name, **kwargs)
    if not callable(getattr(executor, "execute", None)):
        raise ExecutorError(f"executor {name!r} has no execute(agent, task, locations, seconds) method")
    return executor
