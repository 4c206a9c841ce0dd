"""The Python API: one entry function per stage, mirrored by the CLI."""

from __future__ import annotations

import math
from collections.abc import Callable
from itertools import pairwise
from pathlib import Path

from heron.agents import Team, default_team, load_team
from heron.dag import Dag
from heron.data_tables import data_table
from heron.errors import GraphError, HeronError, ProblemError, SceneError, closest_names
from heron.estimate import Estimate, Estimator, nobody_can
from heron.estimate.physics import PhysicsEstimator
from heron.io import read_data_file
from heron.learning import CalibrationStore, HierarchicalLearner
from heron.limits import env_name, limit
from heron.model import Frozen
from heron.problem import Problem, RunningTask, Schedule
from heron.scene import Scene, load_scene
from heron.schedule import solve
from heron.tasks import GoalSpec, SubTask, TaskGraph


class Plan(Frozen):
    """A task graph, its estimate, and the schedule computed from it.

    `problems` names each step that cannot run as scheduled in the scene (a hand-written
    graph lacking a step or a dependency): such a plan is not a success. `notes` are the
    rest of what the pipeline has to say (a quantity it does not plan, an LLM answer repaired).
    """

    scene: str
    graph: TaskGraph
    estimate: Estimate
    schedule: Schedule
    notes: tuple[str, ...] = ()
    problems: tuple[str, ...] = ()

    @property
    def problem(self) -> Problem:
        return self.estimate.problem

    @property
    def runs_as_given(self) -> bool:
        """Whether every scheduled step can run in the scene when it is scheduled."""
        return not self.problems

    def to_dict(self) -> dict:
        return {
            "scene": self.scene,
            **self.graph.to_paper_json(),
            "runs_as_given": self.runs_as_given,
            "problems": list(self.problems),
            "notes": list(self.notes),
            "schedule": self.schedule.to_dict(),
        }


def load_graph(path: str | Path) -> TaskGraph:
    """Read a task graph in the paper's decomposition format."""
    try:
        return TaskGraph.from_paper_json(read_data_file(path))
    except GraphError as exc:
        raise GraphError(f"{path}: {exc}") from None


def estimate(
    graph: TaskGraph, scene: Scene | str, team: Team | None = None, work_area: str | None = None
) -> Estimate:
    """Ground the graph in the scene and estimate durations, capability and travel."""
    scene = load_scene(scene) if isinstance(scene, str | Path) else scene
    return PhysicsEstimator(work_area=work_area).estimate(graph.reduced(), scene, team or default_team())


def plan_graph(
    graph: TaskGraph | str | Path,
    scene: Scene | str = "FloorPlan1",
    team: Team | str | Path | None = None,
    solver: str = "cpsat",
    time_limit: float = 10.0,
    work_area: str | None = None,
    human_doing: str | None = None,
    estimator: Estimator | None = None,
) -> Plan:
    """Estimate and schedule a task graph in a scene: the whole pipeline after decomposition.

    `human_doing` names the sub-task the human is doing now (the paper observes it with
    a VLM); it is planned as already running on the first human of the team, and every
    step it waits for as done.
    """
    graph = graph if isinstance(graph, TaskGraph) else load_graph(graph)
    scene_notes: list[str] = []
    scene = load_scene(scene, scene_notes) if isinstance(scene, str | Path) else scene
    team = load_team(team) if isinstance(team, str | Path) else (team or default_team())
    if estimator is None:
        est = estimate(graph, scene, team, work_area)
    else:
        est = estimator.estimate(graph.reduced(), scene, team)
    problem = est.problem
    notes = tuple(scene_notes)
    if human_doing is not None:
        problem = _human_running(problem, human_doing)
        est = est.replace(problem=problem)
        if problem.done:
            notes += (
                f"{problem.running[0].agent} is doing {problem.running[0].task}, so the steps before it "
                f"are taken as done: {', '.join(problem.done)}",
            )
    schedule = solve(problem, solver=solver, time_limit=time_limit)
    if not schedule.has_solution and (why := nobody_can(est, (t.id for t in problem.open_tasks()))):
        schedule = schedule.replace(reason=why)
    problems = _runs_as_scheduled(graph, scene, est.work_area or work_area, schedule, problem.done)
    return Plan(
        scene=scene.name,
        graph=graph.reduced(),
        estimate=est,
        schedule=schedule,
        problems=problems,
        notes=notes,
    )


def _runs_as_scheduled(
    graph: TaskGraph, scene: Scene, work_area: str | None, schedule: Schedule, before: tuple[str, ...] = ()
) -> tuple[str, ...]:
    """Play the schedule in the symbolic world (each task starting when scheduled, after what
    has finished by then) and say of each step that could not run there why (a put before
    its pickup, when the graph lacks that dependency; a knife in a drawer nobody opens; a
    step no state allows, such as switching on a Fridge), so that a plan of a hand-written
    graph never looks valid when it is not. The `before` steps (before a step the human is
    doing) have happened before the schedule starts."""
    from heron.world import StepFailed, StepImpossible, World

    if not schedule.has_solution:
        return ()
    world = World.initial(scene, work_area)
    for tid in before:
        world.finish(graph.get(tid))
    finishing = sorted(schedule.entries, key=lambda e: e.end)
    done, problems = 0, []
    for e in sorted(schedule.entries, key=lambda e: (e.start, e.end)):
        while done < len(finishing) and finishing[done].end <= e.start + 1e-9:
            world.finish(graph.get(finishing[done].task))
            done += 1
        try:
            world.check(graph.get(e.task))
        except StepImpossible as exc:
            problems.append(
                f"in {scene.name}, {exc}: no order of the steps runs it; remove or replace the step"
            )
        except StepFailed as exc:
            problems.append(
                f"as scheduled in {scene.name}, at {e.start:.2f} s {exc} (the graph lacks a step "
                "or a dependency there; or let HERON decompose the goal)"
            )
    return tuple(problems)


def _human_running(problem: Problem, task_name: str) -> Problem:
    """Mark the human's current action as running (it has just begun) and every step
    before it as done: a person can be doing any step whose predecessors are done, so
    naming a later step says the steps it waits for are behind them. A step that cannot
    be under way (the human cannot do it, or a step before it nobody can do) is refused
    with the steps that could be."""
    tid = SubTask.parse(task_name).id
    ids = [t.id for t in problem.tasks]
    if tid not in ids:
        raise ProblemError(
            f"--human-doing {task_name!r} is not a sub-task of the plan; the plan has "
            f"(any close name first): {closest_names(task_name, ids)}"
        )
    humans = [a.id for a in problem.agents if a.kind == "human"]
    if not humans:
        raise ProblemError("--human-doing needs a human in the team")
    human = humans[0]
    before = _steps_before(problem)

    def unmet(step: str) -> list[str]:
        """The steps before `step` that nobody of the team can do, so cannot be done."""
        return [a for a in ids if a in before[step] and not problem.task(a).duration]

    possible = [t for t in ids if human in problem.task(t).duration and not unmet(t)]
    could = f"steps {human!r} could be doing: {', '.join(possible) or 'none'}"
    if human not in problem.task(tid).duration:
        raise ProblemError(
            f"{human!r} cannot be doing {tid!r}: it may not do that step (see --explain); {could}"
        )
    if blocked := unmet(tid):
        raise ProblemError(
            f"{human!r} cannot be doing {tid!r}: it waits for {', '.join(blocked)}, which no agent "
            f"of the team can do; {could}"
        )
    running = RunningTask(task=tid, agent=human, remaining=problem.task(tid).duration[human])
    done = tuple(t for t in ids if t in before[tid])
    return problem.replace(done=done, running=(running,))


def _steps_before(problem: Problem) -> dict[str, set[str]]:
    """Per task, every task it waits for, directly or through others."""
    return Dag([t.id for t in problem.tasks], [(b, a) for a, b in problem.deps]).descendants()


def check_utterance(text: str) -> None:
    """An instruction is words a person says: bounded in length, not empty."""
    if not text.strip():
        raise HeronError('the goal is empty; say what to make, e.g. "make a salad"')
    if len(text) > (most := limit("max_utterance")):
        raise HeronError(
            f"the goal is {len(text)} characters, longer than {most}; say it shorter "
            f"or raise {env_name('max_utterance')}"
        )


def decompose(
    utterance: str,
    scene: Scene | str,
    llm: str | None = None,
    current: GoalSpec | None = None,
    work_area: str | None = None,
    notes: list[str] | None = None,
) -> TaskGraph:
    """Turn words into a grounded task graph: the embedded recipes, or an LLM when `llm` is set."""
    check_utterance(utterance)
    scene = load_scene(scene) if isinstance(scene, str | Path) else scene
    if llm:
        from heron.decompose.llm import LLMDecomposer

        decomposer = LLMDecomposer(model=llm)
        graph = decomposer.decompose(utterance, scene, current=current)
        if notes is not None:
            notes.extend(decomposer.notes)
        return graph
    from heron.decompose.recipes import RecipeDecomposer

    return RecipeDecomposer(work_area=work_area).decompose(utterance, scene, current=current)


def plan(
    goal: str,
    scene: Scene | str = "FloorPlan1",
    team: Team | str | Path | None = None,
    llm: str | None = None,
    solver: str = "cpsat",
    time_limit: float = 10.0,
    work_area: str | None = None,
    human_doing: str | None = None,
    standins: bool = False,
) -> Plan:
    """The whole pipeline from words: decompose, estimate (physics, or LLM checked by physics), schedule.

    `standins` relabels objects of similar size as types the goal needs and the kitchen
    lacks (`heron.standins`); so does a scene named `FloorPlanN+standins`.
    """
    from heron.decompose.recipes import recipes

    notes: list[str] = []
    scene = _scene(scene, goal, standins, notes)
    graph = decompose(goal, scene, llm=llm, work_area=work_area, notes=notes)
    for type_name, count in graph.goal.quantities if graph.goal else ():
        what = "of each dish" if type_name in recipes() else "object per type"
        notes.append(f"you asked for {count} of {type_name}; HERON plans one (one {what})")
    parts = [name for name, _ in graph.goal.order] if graph.goal else []
    if parts:
        waits = (f"every step of {b} waits for the last steps of {a}" for a, b in pairwise(parts))
        notes.append("in the order you said: " + "; ".join(waits))
    estimator = None
    if llm:
        from heron.estimate.llm import LLMEstimator

        estimator = LLMEstimator(model=llm, work_area=work_area)
    result = plan_graph(
        graph,
        scene,
        team,
        solver=solver,
        time_limit=time_limit,
        work_area=work_area,
        human_doing=human_doing,
        estimator=estimator,
    )
    if estimator is not None:
        notes.extend(estimator.notes)
    return result.replace(notes=(*notes, *result.notes))


def benchmark_task(name: str) -> dict:
    """One of the paper's benchmark tasks from `data/benchmarks/paper.yaml`."""
    tasks = data_table("benchmarks/paper.yaml")["tasks"]
    if name not in tasks:
        raise HeronError(f"unknown benchmark task {name!r}; known: {', '.join(tasks)}")
    return tasks[name]


def benchmark_scene(name: str, kitchen: str | None = None) -> Scene:
    """The scene of a benchmark task, with its proxies relabelled.

    With `kitchen` (any bundled scene), the task runs there: every type its goal needs
    exists through the stand-in rule (`heron.standins`).
    """
    from heron.scene import relabel

    task = benchmark_task(name)
    if kitchen is not None:
        return resolve_scene(kitchen + "+standins", goal=task["goal"])
    scene = load_scene(task["scene"])
    proxies = task.get("proxies") or {}
    return relabel(scene, proxies, name=f"{scene.name}:{name}") if proxies else scene


def resolve_scene(
    ref: str,
    goal: str | None = None,
    current: GoalSpec | None = None,
    paths: bool = True,
    notes: list[str] | None = None,
) -> Scene:
    """A scene by name or path, a benchmark scene `FloorPlanN:task`, or one with stand-ins.

    `FloorPlanN+Flour=Bottle` relabels as written; `FloorPlanN+standins` stands in for
    whatever `goal` needs that the kitchen lacks (see `heron.standins`). With `paths`
    False (the console) only bundled names are accepted: no file is ever looked at.
    `notes` (given) collects what `load_scene` would warn of a scene file.
    """
    from heron.scene import bundled_scene_names
    from heron.standins import SUFFIX, apply_standins, split_name, with_standins

    if paths and Path(ref).exists():
        return load_scene(ref, notes)
    base, chosen = split_name(ref)
    if not paths and base.split(":", 1)[0] not in bundled_scene_names():
        raise SceneError(
            f"unknown scene {ref[:80]!r}: give a bundled scene name ("
            f"{closest_names(ref, bundled_scene_names(), limit=4)}) or a scene JSON object; "
            "file paths are not accepted"
        )
    if ":" in base:  # FloorPlanN:task: the task in that kitchen (its paper kitchen: the paper's proxies)
        kitchen, task = base.split(":", 1)
        paper = benchmark_task(task)["scene"]
        scene = benchmark_scene(task, None if kitchen == paper else kitchen)
    else:
        scene = load_scene(base, notes)
    if chosen is None:
        if goal is None:
            raise HeronError(f"scene {ref!r}: {SUFFIX} needs a goal to know what to stand in for")
        from heron.decompose.recipes import needed_types

        return with_standins(scene, needed_types(goal, current))
    return apply_standins(scene, chosen) if chosen else scene


def _scene(
    scene: Scene | str | Path, goal: str | None = None, standins: bool = False, notes: list[str] | None = None
) -> Scene:
    """The scene a call names; `standins` adds the stand-in rule for `goal`; `notes` as
    in `resolve_scene`."""
    if isinstance(scene, Scene):
        if standins and goal is not None:
            from heron.decompose.recipes import needed_types
            from heron.standins import with_standins

            return with_standins(scene, needed_types(goal))
        return scene
    ref = str(scene)
    if standins and not ref.endswith("+standins") and not Path(ref).exists():
        ref += "+standins"
    return resolve_scene(ref, goal=goal, notes=notes)


def simulate(
    goal: str,
    scene: Scene | str | None = None,
    team: Team | str | Path | None = None,
    seed: int = 0,
    mode: str = "none",
    time_limit: float = 2.0,
    log: str | Path | None = None,
    standins: bool = False,
    thor: str | None = None,
    store: str | Path | None = None,
):
    """One simulated trial of a goal: the closed loop on the ground truth.

    With no scene, a goal naming one of the paper's benchmark dishes runs on its
    benchmark scene (proxies included), anything else on FloorPlan1. `thor` (`ai2thor`,
    or `fake` for HERON's stand-in) also acts every agent's tasks out on an AI2-THOR
    controller as they start; an action AI2-THOR refuses is a failed step. With `store`, the
    learned durations start from the calibration store and are written back after.
    """
    from heron.session import SessionConfig
    from heron.simulate import simulate as run_trial

    scene = _scene(scene if scene is not None else _trial_scene(goal), goal, standins)
    team = load_team(team) if isinstance(team, str | Path) else (team or default_team())
    graph = decompose(goal, scene)
    if mode == "goal_change":
        _check_goal_change(graph, scene)
    config = SessionConfig(time_limit=time_limit)
    calibration = CalibrationStore(store) if store is not None else None
    priors = calibration.priors() if calibration else {}
    executor = None
    if thor is not None:
        from heron.executors.ai2thor import AI2ThorExecutor

        agents = [a.id for a in team.agents]
        executor = AI2ThorExecutor(scene=scene, agents=agents, speed=math.inf, backend=thor)
    trial = run_trial(
        graph,
        scene,
        team,
        seed=seed,
        mode=mode,  # type: ignore[arg-type]
        config=config,
        executor=executor,
        executor_agents="all",
        priors=priors,
    )
    if calibration is not None and isinstance(trial.session.learner, HierarchicalLearner):
        calibration.update(trial.session.learner)
    if log is not None:
        from heron.eventlog import write_log

        write_log(trial.session, log, header=trial.log_header(goal))
    return trial


def _check_goal_change(graph: TaskGraph, scene: Scene) -> None:
    """Mode goal_change must change the goal: its line for the dish, and a change it makes."""
    from heron.errors import SimulationError
    from heron.simulate import goal_change_for

    line = goal_change_for(graph.goal)
    before, after = graph.goal, decompose(line, scene, current=graph.goal).goal
    if before is not None and after is not None and set(after.conditions) == set(before.conditions):
        raise SimulationError(
            f"mode goal_change: the person's change {line!r} (heron/data/goal_changes.yaml) leaves "
            f"{before.dish!r} as it is; use another --mode or change that line"
        )


#: The paper's benchmark dishes and the name of each one's benchmark kitchen.
_BENCHMARK_DISHES = {
    "salad": "salad",
    "baking": "baking",
    "chicken with grilled vegetables": "chicken",
    "tomato pasta": "pasta",
}


def _trial_scene(goal: str) -> Scene:
    """A benchmark dish's paper kitchen (proxies included); FloorPlan1 for anything else."""
    from heron.decompose.recipes import parse_goal

    dish = parse_goal(goal).dish
    return benchmark_scene(_BENCHMARK_DISHES[dish]) if dish in _BENCHMARK_DISHES else load_scene("FloorPlan1")


def replay(log: str | Path):
    """Rebuild a session from its event log (see `heron.replay`); returns (session, header, logged)."""
    from heron.replay import replay as replay_log

    return replay_log(log)


def check_replay(log: str | Path):
    """Replay a log and say where the run differs from it (see `heron.replay.check`);
    returns (session, header, the first difference or None)."""
    from heron.replay import check

    return check(log)


def export_ai2thor(
    goal: str,
    scene: Scene | str = "FloorPlan1",
    team: Team | str | Path | None = None,
    work_area: str | None = None,
    standins: bool = False,
) -> dict:
    """The plan of `goal` as a replayable two-agent AI2-THOR action stream.

    A header with the controller initialisation (scene, `agentCount`, grid size,
    visibility, rendering) and agent start poses, then a time-ordered stream of
    `controller.step` payloads with `wait`s, built by executing the schedule in the
    symbolic world so every id and pose is the one valid at that moment.
    """
    from heron.executors.thor_stream import export_stream

    scene = _scene(scene, goal, standins)
    return export_stream(plan(goal, scene, team, work_area=work_area), scene)


def _looks_like_event_log(path: str | Path) -> bool:
    """Does the file start with an event log's header line (JSON Lines, `"type": "header"`)?"""
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            first = f.readline(4096)
    except OSError:
        return False  # read_data_file says what is wrong with the path
    return first.lstrip().startswith("{") and '"type": "header"' in first and first.rstrip().endswith("}")


def replay_thor(
    export: str | Path | dict,
    controller: str = "ai2thor",
    speed: float = math.inf,
    progress: Callable[[int, int], None] | None = None,
):
    """Replay an AI2-THOR export on a controller (`ai2thor`, or `fake` without Unity).

    Returns a `ReplayOutcome`: every action succeeded and the goal holds, or the first
    failed step with AI2-THOR's errorMessage. Waits are slept for `seconds / speed`;
    `progress(done, total)` is called after each action (and once before the first).
    """
    from heron.executors.thor_stream import check_export, open_controller, replay_stream
    from heron.io import read_data_file

    source = "the export" if isinstance(export, dict) else str(export)
    if not isinstance(export, dict) and _looks_like_event_log(export):
        raise HeronError(
            f"{source} is a HERON event log, not an AI2-THOR export: re-run it with `heron replay`"
        )
    data = check_export(export if isinstance(export, dict) else read_data_file(export), source)
    ctrl = open_controller(data, backend=controller)
    try:
        return replay_stream(data, ctrl, speed=speed, progress=progress)
    finally:
        ctrl.stop()


def console_robot(robot: str, agents: str | Path | None) -> tuple[object | None, Team | None]:
    """The robot side of `heron serve`: the executor named by `robot` and the team file.

    `robot` is "simulated" (the default: `SimulatedRobot` at the speed of each session),
    a registered executor name, or "module:Class" (built once with no arguments; it must
    implement `heron.executors.RobotExecutor`). The console serves one person, so the
    team must hold exactly one human.
    """
    from heron.executors import get_executor

    executor = None if robot == "simulated" else get_executor(robot)
    team = load_team(agents) if agents is not None else None
    if team is not None:
        humans = [a.id for a in team.agents if a.kind == "human"]
        if len(humans) != 1:
            raise HeronError(
                f"{agents}: the console serves one person, but the team has {len(humans)} humans "
                f"({', '.join(humans) or 'none'}); keep exactly one"
            )
    return executor, team
