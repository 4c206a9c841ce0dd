"""HERON's exceptions: one base class, one subclass per kind of problem.

Every message names the offending item and says how to fix it, so the CLI can
print it as one line instead of a traceback.
"""

from __future__ import annotations


class HeronError(Exception):
    """Base class of every error HERON raises on purpose."""


class SceneError(HeronError):
    """A scene could not be found, read, or an object in it could not be resolved."""


class AgentSpecError(HeronError):
    """An agent or team file is malformed."""


class TaskError(HeronError):
    """A sub-task name could not be parsed or names something outside the action space."""


class GraphError(HeronError):
    """A task graph is malformed: duplicate ids, unknown dependencies, or a cycle."""


class ProblemError(HeronError):
    """A scheduling problem is malformed."""


class PlanningError(HeronError):
    """No sequence of sub-tasks reaches the goal in this kitchen (the message says what was asked)."""


class ScheduleError(HeronError):
    """A schedule breaks a rule of its problem (raised by the validator)."""


class SolverError(HeronError):
    """A scheduler back end is unknown or failed."""


class ExecutorError(HeronError):
    """A robot executor is unknown, cannot be loaded, or its controller refused an action."""


class InputFileError(HeronError):
    """An input file is missing, unreadable, or not valid JSON/YAML."""


def closest_names(name: str, choices: list[str] | tuple[str, ...], limit: int = 8) -> str:
    """Format a short 'did you mean' list for error messages."""
    import difflib  # only when a name is wrong

    close = difflib.get_close_matches(name, list(choices), n=3, cutoff=0.6)
    shown = close + [c for c in sorted(choices) if c not in close]
    text = ", ".join(shown[:limit])
    if len(shown) > limit:
        text += f", … ({len(shown)} in all)"
    return text


class SimulationError(HeronError):
    """A simulated trial cannot be run as asked (e.g. mode goal_change for a goal with no change)."""


class SessionError(HeronError):
    """An event does not fit the session's state (e.g. declining a task that is already done)."""


class OutputPathError(HeronError):
    """An output file cannot be written where the user asked (missing folder, not writable, bad type)."""
