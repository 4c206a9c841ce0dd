"""From goal conditions to a task graph: the symbolic world's action model, solved by a planner.

The preconditions and effects of `heron.world.World` (and `data/appliances.yaml`) are
compiled, for the objects the goal and the actions need only, into a grounded STRIPS
problem with conditional effects (`unified-planning`). Fast Downward solves it
(pyperplan, pure Python, after unified-planning's compilers, when Fast Downward is
unavailable); the sequential plan is deordered to a partial order (read/write deordering, as
unified-planning's: two steps stay ordered only when one writes a fact the other reads
or writes; a conditional effect that does not fire in the plan writes nothing, see
`deorder`), mapped to HERON sub-task names (repeats numbered `_1`, `_2`) and
transitively reduced. The model is stricter than the world in three documented ways,
so every plan it finds runs in the world: things are put somewhere only from the work
area, a vessel (bowl, mug, pot) is filled only at the work area, and a toaster takes
only sliced bread, a coffee machine only a mug.
"""

from __future__ import annotations

import hashlib
import threading
from collections.abc import Iterable
from dataclasses import dataclass, field
from functools import cache
from itertools import pairwise
from typing import Any

from heron.data_tables import data_table
from heron.decompose import fast_downward, strips
from heron.decompose.shared_plans import SharedPlans
from heron.errors import PlanningError
from heron.grounding import WORK_AREA_TYPE
from heron.scene import Scene
from heron.tasks import Condition, GoalSpec, SubTask, TaskGraph
from heron.world import WORK_AREA, StepFailed, World

WA = WORK_AREA
_PLACEMENT_ON = {"StoveBurner", "CounterTop", "Plate", "SinkBasin", "DiningTable", "Shelf"}


def appliances() -> dict[str, Any]:
    return data_table("appliances.yaml")


@dataclass
class _Model:
    """The grounded problem being built: fluent names, actions (name -> pre/eff), goal."""

    world: World
    movable: set[str] = field(default_factory=set)
    fixed: set[str] = field(default_factory=set)
    places: set[str] = field(default_factory=set)
    targets: set[str] = field(default_factory=set)
    liquids: set[str] = field(default_factory=set)
    actions: dict[str, tuple[str, list[tuple[str, bool]], list[tuple[list[tuple[str, bool]], str, bool]]]] = (
        field(default_factory=dict)
    )

    def kind(self, t: str, flag: str) -> bool:
        scene = self.world.scene
        return scene.has_type(t) and any(getattr(o, flag) for o in scene.of_type(t))

    def add(
        self,
        key: str,
        task: str,
        pre: list[tuple[str, bool]],
        eff: list[tuple[str, bool]],
        cond: list[tuple[list[tuple[str, bool]], str, bool]] = (),  # type: ignore[assignment]
    ) -> None:
        self.actions[key] = (task, pre, [([], f, v) for f, v in eff] + list(cond))


def _at(o: str, where: str) -> str:
    return f"at__{o}__{where}"


def tools_for(c: Condition) -> set[str]:
    """The tools and appliances the planner may use to reach `c`, in any kitchen: the knife
    to slice, the appliances that can cook, the appliance (and where it fills) for a liquid."""
    table = appliances()
    if c.relation == "sliced":
        return {table["tools"]["slice"]}
    if c.relation == "cooked":
        return set(table["heat_sources"]) | {"Pot", "Pan"} | ({"Toaster"} if c.obj == "Bread" else set())
    if c.relation == "filled":
        fills = {a: r for a, r in table["toggle_effects"].items() if r.get("fills") == c.target}
        return set(fills) | {r["contents"] for r in fills.values()}
    return set()


def relevant(conditions: Iterable[Condition], world: World) -> _Model:
    """The objects the goal names, the tools and appliances its conditions need, and their places."""
    model = _Model(world)
    table = appliances()
    wanted: set[str] = set()
    for c in conditions:
        wanted.add(c.obj)
        wanted |= tools_for(c)
        if c.relation == "cooked":
            model.targets |= tools_for(c)
        elif c.relation == "filled":
            assert c.target is not None
            model.liquids.add(c.target)
            fills = table["toggle_effects"].values()
            model.targets |= {r["contents"] for r in fills if r.get("fills") == c.target}
        elif c.target and c.target != WORK_AREA_TYPE:
            wanted.add(c.target)
            model.targets.add(c.target)
            if c.target == "Toaster":  # it takes only sliced bread (see put's preconditions)
                wanted.add(table["tools"]["slice"])
    wanted = {t for t in wanted if world.scene.has_type(t)}
    todo = list(wanted)
    while todo:  # the places things are in, and what encloses those
        t = todo.pop()
        where = world.where.get(t, "Floor")
        if where not in (WA, "Floor") and where not in wanted:
            wanted.add(where)
            todo.append(where)
    for t in wanted:
        (model.movable if model.kind(t, "pickupable") else model.fixed).add(t)
    model.places = {world.where.get(t, "Floor") for t in model.movable} | {WA}
    model.targets = {t for t in model.targets if world.scene.has_type(t) and t != WORK_AREA_TYPE}
    model.places |= model.targets
    return model


def _reachable(model: _Model, place: str, variant: str | None) -> list[tuple[str, bool]]:
    """Preconditions under which something at `place` can be reached (nothing closed around it)."""
    pre: list[tuple[str, bool]] = []
    if place in model.fixed and model.kind(place, "openable"):
        pre.append((f"opened__{place}", True))
    if place in model.movable and variant is not None:
        pre.append((_at(place, variant), True))
        if variant in model.fixed and model.kind(variant, "openable"):
            pre.append((f"opened__{variant}", True))
    return pre


def _ground_moves(model: _Model, o: str) -> None:
    """Taking `o` out of wherever it may be, putting it into each target, slicing it."""
    table = appliances()
    for place in sorted(model.places - {o, WA}):
        variants = _container_places(model, place) if place in model.movable else [None]
        for v in variants:
            if v == o:
                continue
            pre = [(_at(o, place), True), *_reachable(model, place, v)]
            model.add(
                f"pickup__{o}__{place}__{v}",
                f"pickup_{o}",
                pre,
                [(_at(o, WA), True), (_at(o, place), False)],
            )
    for r in sorted(model.targets - {o}):
        if not _accepts(r, o):
            continue
        prep = "on" if r in _PLACEMENT_ON else "in"
        pre = [(_at(o, WA), True)]
        if r in model.movable:
            pre.append((_at(r, WA), True))
        elif model.kind(r, "openable"):
            pre.append((f"opened__{r}", True))
        if r == "Toaster":
            pre.append((f"sliced__{o}", True))
        model.add(f"put__{o}__{r}", f"put_{o}_{prep}_{r}", pre, [(_at(o, r), True), (_at(o, WA), False)])
    knife = table["tools"]["slice"]
    if model.kind(o, "sliceable") and knife in model.movable and o != knife:
        pre = [(_at(o, WA), True), (_at(knife, WA), True), (f"sliced__{o}", False)]
        model.add(f"slice__{o}", f"slice_{o}", pre, [(f"sliced__{o}", True)])


def _ground(model: _Model) -> None:  # noqa: C901 (one block per verb)
    """All grounded sub-tasks over the relevant objects, as STRIPS actions."""
    table = appliances()
    for o in sorted(model.movable):
        _ground_moves(model, o)
    for c in sorted(t for t in model.fixed if model.kind(t, "openable")):
        model.add(f"open__{c}", f"open_{c}", [(f"opened__{c}", False)], [(f"opened__{c}", True)])
        model.add(f"close__{c}", f"close_{c}", [(f"opened__{c}", True)], [(f"opened__{c}", False)])
    for source, spec in table["heat_sources"].items():
        if source not in model.fixed:
            continue
        vessels = [v for v in spec["vessels"] if v in model.movable]
        for v in vessels:
            pre = [(_at(v, source), True)]
            if model.kind(source, "openable"):
                pre.append((f"opened__{source}", False))
            inside = [([(_at(k, v), True)], f"cooked__{k}", True) for k in sorted(model.movable - {v})]
            model.add(f"heat__{v}__{source}", f"Heat_{v}_by_{source}", pre, [(f"cooked__{v}", True)], inside)
    for x in sorted(t for t in model.fixed if model.kind(t, "toggleable")):
        if x in table["heat_sources"]:
            continue  # heating switches these on and off within one step
        rule = table["toggle_effects"].get(x, {})
        cond = []
        for k in sorted(model.movable):
            if rule.get("cooks"):
                cond.append(([(_at(k, rule["contents"]), True)], f"cooked__{k}", True))
            if rule.get("fills"):
                cond.append(([(_at(k, rule["contents"]), True)], f"filled__{k}__{rule['fills']}", True))
        model.add(f"on__{x}", f"toggle_on_{x}", [(f"on__{x}", False)], [(f"on__{x}", True)], cond)
        model.add(f"off__{x}", f"toggle_off_{x}", [(f"on__{x}", True)], [(f"on__{x}", False)])


def _container_places(model: _Model, container: str) -> list[str]:
    """Where a movable container can be while something is taken out of it."""
    spots = {model.world.where.get(container, "Floor"), WA} | {
        t for t in model.targets if t not in model.movable
    }
    return sorted(spots - {container})


#: AI2-THOR's placement limits the planner keeps: a toaster takes bread, a coffee machine a mug.
_ONLY = {"Toaster": ("Bread",), "CoffeeMachine": ("Mug", "Cup")}


def _accepts(receptacle: str, obj: str) -> bool:
    return obj in _ONLY.get(receptacle, (obj,))


def _check_achievable(
    model: _Model, initial: set[str], goal: list[tuple[str, bool]], conditions: tuple[Condition, ...]
) -> None:
    """A goal fact that no sub-task can make true (or false) is named here, with the rule
    that rules it out, instead of coming back from the planner as a bare "unsolvable"."""
    made = {(f, v) for _task, _pre, effects in model.actions.values() for _c, f, v in effects}
    for condition, (fact, value) in zip(conditions, goal, strict=True):
        if ((fact in initial) == value) or (fact, value) in made:
            continue
        why = "no sub-task of this kitchen can bring it about"
        target = condition.target or ""
        if condition.relation in ("in", "on") and not _accepts(target, condition.obj):
            why = f"a {target} takes only {' or '.join(_ONLY[target])}"
        raise PlanningError(f"cannot reach '{condition}': {why}")


def _initial(model: _Model) -> set[str]:
    w = model.world
    facts = {_at(o, w.where.get(o, "Floor")) for o in model.movable}
    facts |= {f"opened__{c}" for c in w.opened}
    facts |= {f"sliced__{o}" for o in w.sliced} | {f"cooked__{o}" for o in w.cooked}
    facts |= {f"on__{x}" for x in w.switched_on}
    facts |= {f"filled__{o}__{liquid}" for o, liquid in w.filled.items()}
    return facts


def _goal_facts(model: _Model, conditions: Iterable[Condition]) -> list[tuple[str, bool]]:
    out: list[tuple[str, bool]] = []
    for c in conditions:
        o, rel, t = c.obj, c.relation, c.target
        if rel in ("in", "on", "not_in", "not_on"):
            assert t is not None
            if o not in model.movable:
                raise PlanningError(f"cannot reach '{c}': a {o} cannot be picked up and moved")
            out.append((_at(o, WA if t == WORK_AREA_TYPE else t), not rel.startswith("not")))
        elif rel == "filled":
            out.append((f"filled__{o}__{t}", True))
        else:
            name = {"sliced": "sliced", "cooked": "cooked", "open": "opened", "closed": "opened"}
            name |= {"switched_on": "on", "switched_off": "on"}
            out.append((f"{name[rel]}__{o}", rel not in ("closed", "switched_off")))
    return out


def leave_as_found(conditions: Iterable[Condition], world: World) -> list[Condition]:
    """Fridges and microwaves closed again and appliances off, if they were and the plan uses them."""
    model = relevant(conditions, world)
    table = appliances()
    extra = [
        Condition(obj=c, relation="closed")
        for c in table["close_after_use"]
        if c in model.fixed and c not in world.opened
    ]
    extra += [
        Condition(obj=x, relation="switched_off")
        for x in table["switch_off_after_use"]
        if x in model.fixed and x not in world.switched_on and x not in table["heat_sources"]
    ]
    named = {(c.obj, c.relation) for c in conditions}
    contrary = {"closed": "open", "switched_off": "switched_on"}
    return [c for c in extra if (c.obj, contrary[c.relation]) not in named and c not in conditions]


def plan_conditions(conditions: tuple[Condition, ...], world: World) -> TaskGraph:
    """The reduced task graph that takes `world` to a state meeting every condition."""
    key = _state_key(conditions, world)
    cached = _CACHE.get(key)
    if cached is None:
        cached = _solve(conditions, world)
        if len(_CACHE) > 512:
            _CACHE.clear()
        _CACHE[key] = cached
    return cached


_CACHE: dict[str, TaskGraph] = {}


def clear_caches() -> None:
    """Forget every cached plan (for benchmarks that time cold planning), shared ones too."""
    _CACHE.clear()
    _PROBLEMS.clear()
    _NEEDED.clear()
    if _SHARED is not None:
        _SHARED.clear()


def _state_key(conditions: tuple[Condition, ...], world: World) -> str:
    state = (
        sorted(world.where.items()),
        sorted(world.opened),
        sorted(world.sliced),
        sorted(world.cooked),
        sorted(world.switched_on),
        sorted(world.filled.items()),
        world.work_area,
        _scene_digest(world.scene),
        [str(c) for c in conditions],
    )
    return hashlib.sha1(repr(state).encode()).hexdigest()


_DIGESTS: dict[int, tuple[object, str]] = {}


def _scene_digest(scene: object) -> str:
    """A digest of the scene's objects (cached per scene object)."""
    hit = _DIGESTS.get(id(scene))
    if hit is not None and hit[0] is scene:
        return hit[1]
    digest = hashlib.sha1(repr(getattr(scene, "objects", ())).encode()).hexdigest()
    _DIGESTS[id(scene)] = (scene, digest)
    return digest


def _solve(conditions: tuple[Condition, ...], world: World) -> TaskGraph:
    model = relevant(conditions, world)
    _ground(model)
    goal = _goal_facts(model, conditions)
    initial = _initial(model)
    if all((f in initial) == v for f, v in goal):
        return TaskGraph(tasks=())
    _check_achievable(model, initial, goal, conditions)
    # Kitchens that compile to the same grounded problem share one solution.
    key = hashlib.sha1(repr((list(model.actions.items()), sorted(initial), goal)).encode()).hexdigest()
    with _PLANNER_LOCK:  # one planner run at a time: the engine object is shared, not thread-safe
        if key not in _PROBLEMS:
            if len(_PROBLEMS) > 512:
                _PROBLEMS.clear()
            graph = _SHARED.claim(key) if _SHARED is not None else None
            if graph is None:
                try:
                    graph = _named_graph(*_run_planner(model, initial, goal, conditions))
                finally:
                    if _SHARED is not None and graph is None:
                        _SHARED.release(key)  # a waiter solves it itself (and gets this error)
                if _SHARED is not None:
                    _SHARED.put(key, graph)
            _PROBLEMS[key] = graph
        return _PROBLEMS[key]


_PROBLEMS: dict[str, TaskGraph] = {}
_PLANNER_LOCK = threading.Lock()
_SHARED: SharedPlans | None = None


def share_plans(path: str | None) -> None:
    """Share solved problems with the other processes that name the SQLite file `path`
    (the console's server and its workers, forked after this; `shared_plans`); None:
    this process's own only."""
    global _SHARED
    _SHARED = SharedPlans(path) if path is not None else None


def shared_plans_path() -> str | None:
    """The file this process shares solved problems through (`share_plans`), if any."""
    return _SHARED.path if _SHARED is not None else None


def _run_planner(
    model: _Model, initial: set[str], goal: list[tuple[str, bool]], conditions: tuple[Condition, ...]
) -> tuple[list[str], list[tuple[int, int]]]:
    """Solve with Fast Downward (pyperplan if unavailable); the steps and the deordered edges."""
    task = strips_task(model, initial, goal)
    keys = {a.name: a.key for a in task.actions}
    plan = eliminate(model, initial, goal, [keys[name] for name in _solve_task(task, conditions)])
    return [model.actions[k][0] for k in plan], deorder(model, initial, plan)


def strips_task(model: _Model, initial: set[str], goal: list[tuple[str, bool]]) -> strips.Task:
    """The grounded problem as a propositional task: facts named in order of first use
    (each action's preconditions, then each effect's condition and fact; the goal; the
    initial facts, sorted), as the planner has always named and ordered them."""
    facts: dict[str, str] = {}

    def lit(name: str, value: bool) -> strips.Literal:
        if name not in facts:
            facts[name] = strips.pddl_name("f_", name)
        return facts[name], value

    actions = [
        strips.Action(
            strips.pddl_name("a_", key),
            key,
            tuple(lit(n, v) for n, v in pre),
            tuple(
                (tuple(lit(n, v) for n, v in cond), lit(name, value)[0], value)
                for cond, name, value in effects
            ),
        )
        for key, (_task, pre, effects) in model.actions.items()
    ]
    goal_literals = tuple(lit(n, v) for n, v in goal)
    for name in sorted(initial):
        lit(name, True)
    strips.unique(facts)
    strips.unique({a.key: a.name for a in actions})
    return strips.Task(
        tuple(facts.values()), tuple(actions), frozenset(facts[n] for n in initial), goal_literals
    )


def up_problem(task: strips.Task) -> Any:
    """The task as a unified-planning problem (for its engines: pyperplan, or Fast Downward's
    own driver where the wheel's layout is not the one `fast_downward` expects)."""
    import unified_planning.shortcuts as up

    up.get_environment().credits_stream = None
    fluents = {name: up.Fluent(name, up.BoolType()) for name in task.facts}

    def lit(literal: strips.Literal) -> Any:
        return fluents[literal[0]]() if literal[1] else up.Not(fluents[literal[0]]())

    problem = _problem_class()("heron")
    for a in task.actions:
        action = up.InstantaneousAction(a.name)
        for literal in a.pre:
            action.add_precondition(lit(literal))
        for cond, name, value in a.effects:
            action.add_effect(fluents[name](), value, up.And(*map(lit, cond)) if cond else True)
        problem.add_action(action)
    for literal in task.goal:
        problem.add_goal(lit(literal))
    for name, fluent in fluents.items():
        problem.add_fluent(fluent, default_initial_value=False)
        if name in task.initial:
            problem.set_initial_value(fluent(), True)
    return problem


def eliminate(model: _Model, initial: set[str], goal: list[tuple[str, bool]], plan: list[str]) -> list[str]:
    """The plan without steps it does not need (greedy action elimination).

    Fast Downward's `lama-first` search is satisficing: after a goal change it once put
    the pasta in the bowl and took it out again before the pot. Each step in turn is
    dropped together with every later step that then cannot run; if the rest still
    reaches the goal, the shorter plan is kept. The result is still a valid plan.
    """
    i = 0
    while i < len(plan):
        shorter = _without(model, initial, plan, i)
        if shorter is not None and _reaches(model, initial, goal, shorter):
            plan = shorter
        else:
            i += 1
    return plan


def _without(model: _Model, initial: set[str], plan: list[str], drop: int) -> list[str] | None:
    """`plan` without step `drop` and every later step whose preconditions then fail."""
    state, kept = set(initial), []
    for i, key in enumerate(plan):
        if i == drop:
            continue
        _task, pre, _effects = model.actions[key]
        if all((f in state) == v for f, v in pre):
            state = _apply(model, state, key)
            kept.append(key)
    return kept if len(kept) < len(plan) else None


def _reaches(model: _Model, initial: set[str], goal: list[tuple[str, bool]], plan: list[str]) -> bool:
    state = set(initial)
    for key in plan:
        state = _apply(model, state, key)
    return all((f in state) == v for f, v in goal)


def _fired(model: _Model, state: set[str], key: str) -> list[tuple[str, bool]]:
    """The effects of action `key` that take place in `state` (their conditions hold)."""
    _task, _pre, effects = model.actions[key]
    return [(f, v) for cond, f, v in effects if all((c in state) == want for c, want in cond)]


def _after(state: set[str], fired: list[tuple[str, bool]]) -> set[str]:
    """The state once `fired` effects apply: deletes first, then adds (the planner's semantics)."""
    return (state - {f for f, v in fired if not v}) | {f for f, v in fired if v}


def _apply(model: _Model, state: set[str], key: str) -> set[str]:
    """The state after action `key`."""
    return _after(state, _fired(model, state, key))


def deorder(model: _Model, initial: set[str], plan: list[str]) -> list[tuple[int, int]]:
    """The orderings (step index pairs) of the sequential `plan` that every linearisation keeps.

    Read/write deordering, as unified-planning's: a step stays after the last writer of
    each fact it reads or writes, and a writer stays after every earlier reader. One
    refinement: a conditional effect that does not fire in the plan (the pot's heat
    cooks nothing in the pan) writes nothing. Its condition is still read, so its
    writers keep their order around the step and it fires in no linearisation either.
    Without it, every two heating steps write each other's `cooked` facts and stay
    ordered: two pots on two burners could not boil at the same time.
    """
    state = set(initial)
    last_writer: dict[str, int] = {}
    readers: dict[str, list[int]] = {}
    edges: set[tuple[int, int]] = set()
    for i, key in enumerate(plan):
        _task, pre, effects = model.actions[key]
        fired = _fired(model, state, key)
        reads = {f for f, _ in pre} | {c for cond, _, _ in effects for c, _ in cond} | {f for f, _ in fired}
        for f in sorted(reads):
            if (writer := last_writer.get(f)) is not None:
                edges.add((writer, i))
            readers.setdefault(f, []).append(i)
        for f, _ in fired:
            last_writer[f] = i
            edges.update((r, i) for r in readers[f] if r != i)
        state = _after(state, fired)
    return sorted(edges)


@cache
def _problem_class() -> Any:
    """unified-planning's Problem, with its `kind` computed once.

    The kind (a scan of every action for static fluents) is asked for about seven times
    a solve, by the engine checks and the PDDL writer; it was 40 % of a cold plan. The
    problem is complete before the first ask and never changed after.
    """
    from unified_planning.model import Problem

    class KindOnceProblem(Problem):
        _heron_kind: Any = None

        @property
        def kind(self) -> Any:
            if self._heron_kind is None:
                self._heron_kind = super().kind
            return self._heron_kind

    return KindOnceProblem


def _solve_task(task: strips.Task, conditions: tuple[Condition, ...]) -> list[str]:
    """The names of the plan's actions, in order: by the wheel's Fast Downward from the
    task's PDDL when it can (no unified-planning import), else by a unified-planning engine."""
    if fast_downward.available():
        actions, status = fast_downward.plan(task)
        if actions is None:
            raise _no_plan(conditions, "fast-downward", status)
        return actions
    import unified_planning.shortcuts as up
    from unified_planning.engines import CompilationKind, PlanGenerationResultStatus

    engine = _engine()
    problem = up_problem(task)
    if engine == "fast-downward":
        result = _fast_downward().solve(problem)
        plan = result.plan
    else:
        compiled = problem
        maps: list[Any] = []
        for kind in (
            CompilationKind.CONDITIONAL_EFFECTS_REMOVING,
            CompilationKind.NEGATIVE_CONDITIONS_REMOVING,
        ):
            with up.Compiler(problem_kind=compiled.kind, compilation_kind=kind) as compiler:
                res = compiler.compile(compiled, kind)
            compiled, maps = res.problem, [res.map_back_action_instance, *maps]
        with up.OneshotPlanner(name="pyperplan") as planner:
            result = planner.solve(compiled)
        plan = result.plan
        if plan is not None:
            for back in maps:
                plan = plan.replace_action_instances(back)
    if (
        result.status
        not in (
            PlanGenerationResultStatus.SOLVED_SATISFICING,
            PlanGenerationResultStatus.SOLVED_OPTIMALLY,
        )
        or plan is None
    ):
        raise _no_plan(conditions, engine, result.status.name.lower())
    return [a.action.name for a in plan.actions]


def _no_plan(conditions: tuple[Condition, ...], engine: str, status: str) -> PlanningError:
    wanted = ", ".join(str(c) for c in conditions)
    return PlanningError(
        f"no sequence of HERON's sub-tasks reaches: {wanted} in this kitchen ({engine}: {status}); "
        "check that the objects named can be moved, cut or heated"
    )


@cache
def _fast_downward() -> Any:
    """Fast Downward writing its translation next to the plan file, not in the working directory.

    Its driver writes `output.sas` to the current directory by default: two planners
    running at once (test workers, server threads) would read each other's problems.
    """
    import os

    from up_fast_downward.fast_downward import FastDownwardPDDLPlanner

    class PrivateFastDownward(FastDownwardPDDLPlanner):
        def _base_cmd(self, plan_filename: str) -> list[str]:
            cmd = super()._base_cmd(plan_filename)
            sas = os.path.join(os.path.dirname(plan_filename), "output.sas")
            return [*cmd[:2], "--sas-file", sas, *cmd[2:]]

    engine = PrivateFastDownward(log_level="warning")
    engine.skip_checks = True  # the problem is built here, in the kind it supports
    return engine


@cache
def _engine() -> str:
    """Fast Downward when its engine is installed, else pyperplan."""
    import unified_planning.shortcuts as up

    names = up.get_environment().factory.engines
    for name in ("fast-downward", "pyperplan"):
        if name in names:
            return name
    raise PlanningError("no classical planner installed: pip install up-fast-downward (or up-pyperplan)")


def _named_graph(steps: list[str], edges: list[tuple[int, int]]) -> TaskGraph:
    """Sub-task names for plan steps (repeats numbered in plan order) and the reduced graph."""
    counts: dict[str, int] = {}
    for s in steps:
        counts[s] = counts.get(s, 0) + 1
    seen: dict[str, int] = {}
    ids = []
    for s in steps:
        if counts[s] > 1:
            seen[s] = seen.get(s, 0) + 1
            ids.append(f"{s}_{seen[s]}")
        else:
            ids.append(s)
    tasks = tuple(SubTask.parse(i) for i in ids)
    deps = tuple(dict.fromkeys((ids[a], ids[b]) for a, b in sorted(edges)))  # plan order: reproducible
    return TaskGraph(tasks=tasks, deps=deps).reduced()


def execute(graph: TaskGraph, world: World) -> World:
    """Run the graph's sub-tasks in a dependency order on a copy of `world`; StepFailed if one cannot."""
    import networkx as nx

    w = world.copy()
    g = graph.digraph()
    for tid in nx.lexicographical_topological_sort(g, key=graph.ids().index):
        task = graph.get(tid)
        w.check(task)
        w.finish(task)
    return w


def verify(graph: TaskGraph, world: World, conditions: Iterable[Condition]) -> None:
    """Every graph HERON returns runs in the symbolic world and meets its goal; else PlanningError."""
    try:
        end = execute(graph, world)
    except StepFailed as exc:
        raise PlanningError(f"the task graph cannot be executed in the symbolic world: {exc}") from None
    unmet = [str(c) for c in conditions if not end.holds(c)]
    if unmet:
        raise PlanningError(f"the task graph does not reach its goal: {', '.join(unmet)} would not hold")


def plan_goal(
    goal: GoalSpec,
    scene: Scene,
    work_area: str | None = None,
    world: World | None = None,
    allow_empty: bool = False,
) -> TaskGraph:
    """The reduced task graph reaching `goal` from `world` (default: the start), executed and checked."""
    from heron.decompose.recipes import DecompositionError

    _check_scene(goal, scene)
    state = world or World.initial(scene, work_area)
    conditions = goal_conditions(goal, state)
    graph = plan_conditions(conditions, state)
    if not graph.tasks and not allow_empty:
        raise DecompositionError(
            f"nothing to do for {goal.utterance!r}: {', '.join(map(str, goal.conditions))} already holds"
        )
    verify(graph, state, conditions)
    graph = in_order(graph, goal, state)
    return graph.replace(goal=goal.replace(conditions=conditions))


def in_order(graph: TaskGraph, goal: GoalSpec, world: World) -> TaskGraph:
    """`graph` with the order the person said (`goal.order`, "a salad, then a coffee"):
    every step of a later part waits for the earlier part's last steps.

    A part's steps are the steps that make its conditions (and what `leave_as_found`
    adds for them) hold, with all their predecessors, less the earlier parts' steps (a
    knife both use is fetched for the first). The last steps of a part are those no other
    step of it waits for. A later part's steps are never predecessors of an earlier
    part's, so the added edges make no cycle, and the graph still runs (it only has
    fewer orders). The same for the embedded planner's graph and an LLM's."""
    if len(goal.order) < 2:
        return graph
    import networkx as nx

    g = graph.digraph()
    wanted = [(*conds, *leave_as_found(conds, world)) for _, conds in goal.order]
    making = _makers(graph, world, {c for part in wanted for c in part})
    taken: set[str] = set()
    parts: list[set[str]] = []
    for part in wanted:
        ends = {making[c] for c in part if c in making}
        steps = set().union(*({t, *nx.ancestors(g, t)} for t in ends)) - taken if ends else set()
        taken |= steps
        parts.append(steps)
    deps = list(graph.deps)
    for before, after in pairwise(parts):
        last = [t for t in graph.ids() if t in before and not any(s in before for s in g.successors(t))]
        first = [t for t in graph.ids() if t in after and not any(p in after for p in g.predecessors(t))]
        deps += [(a, b) for a in last for b in first]
    ordered = graph.replace(deps=tuple(dict.fromkeys(deps))).reduced()
    verify(ordered, world, [c for part in wanted for c in part if c in making])  # still reached
    return ordered


def _makers(graph: TaskGraph, world: World, conditions: set[Condition]) -> dict[Condition, str]:
    """For each of `conditions` the graph's run makes hold at its end, the step that last made it hold."""
    import networkx as nx

    w = world.copy()
    g = graph.digraph()
    making: dict[Condition, str] = {}
    for tid in nx.lexicographical_topological_sort(g, key=graph.ids().index):
        before = {c for c in conditions if w.holds(c)}
        task = graph.get(tid)
        w.check(task)
        w.finish(task)
        for c in conditions:
            if c not in before and w.holds(c):
                making[c] = tid
            elif c in before and not w.holds(c):
                making.pop(c, None)
    return making


def goal_conditions(goal: GoalSpec, world: World) -> tuple[Condition, ...]:
    """What a plan for `goal` from `world` must reach: its conditions and `leave_as_found`'s."""
    return (*goal.conditions, *leave_as_found(goal.conditions, world))


def needs_step(goal: GoalSpec, world: World, task: str) -> bool:
    """Whether every plan `plan_goal` could give for `goal` from `world` has a `task` step
    (an `open_Drawer`, whatever its repeat number). True only when proved: without any
    `task` action the goal is out of reach even in the delete relaxation of the grounded
    problem (a fact value once reached stays reachable), which over-approximates what any
    plan can reach. False when not proved. A fixpoint over a few dozen actions, against
    a planner run (tens of milliseconds and a process) to find the same."""
    conditions = goal_conditions(goal, world)
    key = (_state_key(conditions, world), task)
    if key not in _NEEDED:
        if len(_NEEDED) > 512:
            _NEEDED.clear()
        _NEEDED[key] = _needs(conditions, world, task)
    return _NEEDED[key]


_NEEDED: dict[tuple[str, str], bool] = {}


def _needs(conditions: tuple[Condition, ...], world: World, task: str) -> bool:
    """`needs_step` for these conditions (the goal's and `leave_as_found`'s)."""
    model = relevant(conditions, world)
    _ground(model)
    try:
        wanted = _goal_facts(model, conditions)
    except PlanningError:
        return False  # `plan_goal` says why
    initial = _initial(model)
    names = {f for f, _ in wanted} | {f for _t, pre, _e in model.actions.values() for f, _ in pre}
    for _t, _p, effects in model.actions.values():
        names |= {n for cond, f, _ in effects for n in (f, *dict(cond))}
    reached = {(f, f in initial) for f in names}
    actions = [(pre, effects) for t, pre, effects in model.actions.values() if t != task]
    grew = True
    while grew:
        grew = False
        for pre, effects in actions:
            if all(p in reached for p in pre):
                for cond, f, value in effects:
                    if (f, value) not in reached and all(c in reached for c in cond):
                        reached.add((f, value))
                        grew = True
    return not all(w in reached for w in wanted)


def _check_scene(goal: GoalSpec, scene: Scene) -> None:
    from heron.decompose.recipes import DecompositionError, missing_message

    names = [t for c in goal.conditions for t in (c.obj, c.target) if t and t[0].isupper()]
    liquids = set(data_table("goal_language.yaml")["liquids"].values())
    if any(c.relation == "sliced" for c in goal.conditions) and not scene.has_type("Knife"):
        names.append("Knife")  # slicing is done with the scene's Knife (world.py's rule)
    missing = sorted({t for t in names if not scene.has_type(t) and t not in liquids})
    if missing:
        needed = [t for t in dict.fromkeys(names) if t not in liquids]
        raise DecompositionError(missing_message(scene, missing, needed, goal.utterance))
