"""A grounded propositional planning task and its PDDL, written without unified-planning.

The task planner's problems are STRIPS with negative preconditions and conditional
effects over boolean facts. Fast Downward (the wheel's translator and search binary,
`fast_downward`) reads them as PDDL text. Building them through unified-planning first
cost more than the search: its `Environment` imports every engine, and the engines
import ConfigSpace, which imports scipy.stats (over a second of a cold `heron plan`).
The names and the order of facts, actions, effects and goals are the ones the
unified-planning route gave, so Fast Downward translates the same task and finds the
same plans (tests compare the two translations for every dish in every kitchen).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from heron.errors import PlanningError

Literal = tuple[str, bool]
#: (condition, fact, value): the fact takes the value when every condition literal holds.
Effect = tuple[tuple[Literal, ...], str, bool]
_NAME = re.compile(r"[a-z][a-z0-9_-]*")


@dataclass(frozen=True)
class Action:
    name: str  # the PDDL name
    key: str  # the task planner's own key of the action
    pre: tuple[Literal, ...]
    effects: tuple[Effect, ...]


@dataclass(frozen=True)
class Task:
    """Facts (PDDL names, in the order written), actions, the true facts at the start, the goal."""

    facts: tuple[str, ...]
    actions: tuple[Action, ...]
    initial: frozenset[str]
    goal: tuple[Literal, ...]

    def domain(self) -> str:
        conditional = any(cond for a in self.actions for cond, _, _ in a.effects)
        needs = ":strips :negative-preconditions" + (" :conditional-effects" if conditional else "")
        lines = ["(define (domain heron-domain)", f" (:requirements {needs})", " (:predicates"]
        lines += [f"  ({f})" for f in self.facts]
        lines.append(" )")
        for a in self.actions:
            lines += [
                f" (:action {a.name}",
                "  :parameters ()",
                f"  :precondition (and {' '.join(_literal(lit) for lit in a.pre)})",
                f"  :effect (and {' '.join(_effect(e) for e in a.effects)}))",
            ]
        return "\n".join([*lines, ")", ""])

    def problem(self) -> str:
        init = " ".join(f"({f})" for f in self.facts if f in self.initial)
        goal = " ".join(_literal(lit) for lit in self.goal)
        return "\n".join(
            [
                "(define (problem heron-problem)",
                " (:domain heron-domain)",
                f" (:init {init})",
                f" (:goal (and {goal}))",
                ")",
                "",
            ]
        )


def _literal(lit: Literal) -> str:
    return f"({lit[0]})" if lit[1] else f"(not ({lit[0]}))"


def _effect(effect: Effect) -> str:
    cond, fact, value = effect
    change = _literal((fact, value))
    return f"(when (and {' '.join(_literal(c) for c in cond)}) {change})" if cond else change


def pddl_name(prefix: str, name: str) -> str:
    """The PDDL name of a fact or action: unified-planning's for these names (the task
    planner's '__' separators as '_x_', lower case); an error for a name PDDL cannot hold."""
    written = (prefix + name.replace("__", "_X_")).lower()
    if not _NAME.fullmatch(written):
        raise PlanningError(
            f"the task planner cannot name {name!r} in PDDL (letters, digits, '_' and '-' only)"
        )
    return written


def unique(names: dict[str, str]) -> None:
    """Check that no two of the task planner's names share a PDDL name (lower case could)."""
    seen: dict[str, str] = {}
    for own, written in names.items():
        if seen.setdefault(written, own) != own:
            raise PlanningError(
                f"the task planner's {seen[written]!r} and {own!r} are both {written!r} in PDDL"
            )
