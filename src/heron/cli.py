"""The `heron` command: a thin layer over the Python API (`heron.api`)."""

from __future__ import annotations

import atexit
import contextlib
import gc
import importlib.util
import json
import math
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Annotated, NoReturn

import typer

from heron.errors import HeronError, OutputPathError
from heron.io import check_output_path, format_validation_error, printable, probe_folder, write_atomic

if TYPE_CHECKING:
    import socket

    from heron.estimate import Estimate
    from heron.problem import Problem, Schedule


@contextlib.contextmanager
def _imports_without_gc() -> Iterator[None]:
    """Import a command's modules with the cyclic garbage collector paused: the imports
    allocate hundreds of thousands of long-lived objects (pydantic's schemas, numpy,
    OR-Tools) and nothing to collect, and the collections they set off took about 7 %
    of `heron solve`'s CPU time (2 cores, 2026). Then those objects are frozen (left out of
    later collections) and the collector is back as it was."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        gc.freeze()
        if was:
            gc.enable()


def _lazy(name: str) -> ModuleType:
    """`name`, imported on first attribute use: `heron --help` need not load the solvers,
    scipy or the physics (they took most of the 1.4 s start-up)."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    assert spec is not None and spec.loader is not None
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    parent, _, child = name.rpartition(".")
    setattr(sys.modules[parent], child, module)
    return module


api = _lazy("heron.api")

#: Plain (click) help, not typer's rich panels: rendering those imports rich.markdown and
#: rich.traceback, 0.27 s of the 0.5 s `heron --help` took (2 cores, 2026).
app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="HERON: human-robot collaboration planner.",
    rich_markup_mode=None,
)


def _show_version(value: bool) -> None:
    if value:
        from heron import __version__

        print(f"heron {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version", help="print HERON's version and exit", callback=_show_version, is_eager=True
        ),
    ] = False,
) -> None:
    """HERON: human-robot collaboration planner."""


scenes_app = typer.Typer(
    help="List the bundled kitchens, or show one.", invoke_without_command=True, rich_markup_mode=None
)
app.add_typer(scenes_app, name="scenes")
calibration_app = typer.Typer(
    help="Show or reset the learned durations kept across sessions.", rich_markup_mode=None
)
app.add_typer(calibration_app, name="calibration")
StoreOpt = Annotated[
    Path, typer.Option("--store", help="calibration store (SQLite), per agent profile and verb")
]
DEFAULT_STORE = Path("heron-calibration.sqlite")


class _Out:
    """Console on the current stdout; wide when it is not a terminal, so ids are never cut."""

    def __getattr__(self, name: str):
        from rich.console import Console  # not at import: `heron --help` needs no rich

        width = None if sys.stdout.isatty() else 200
        # emoji=False: a ':name:' in an id is printed as it is, not as an emoji
        return getattr(Console(highlight=False, soft_wrap=True, width=width, emoji=False), name)


out = _Out()


def _between(low: float, high: float) -> Callable[[float | None], float | None]:
    """Option callback checking a float is finite and in [low, high], in that order.

    typer's own min/max check runs first and calls NaN "more than the maximum", so the
    float options check their range here instead (the range is stated in their help).
    """

    def check(value: float | None) -> float | None:
        if value is None:
            return value
        if not math.isfinite(value):
            raise typer.BadParameter(
                f"{value} is not a finite number; give a number from {low:g} to {high:g}"
            )
        if not low <= value <= high:
            raise typer.BadParameter(f"{value:g} is out of range; give a number from {low:g} to {high:g}")
        return value

    return check


SolverOpt = Annotated[
    str, typer.Option("--solver", help="cpsat | milp | greedy | fifo, or a registered one (see the README)")
]
TimeOpt = Annotated[
    float,
    typer.Option(
        "--time-limit", help="seconds the solver may use (0.001 to 86400)", callback=_between(0.001, 86400.0)
    ),
]
#: simulate and bench re-plan reproducibly: CP-SAT's budget is its deterministic time, so the
#: same seed gives the same trial on any machine, and a loaded one only takes longer.
ReplanTimeOpt = Annotated[
    float,
    typer.Option(
        "--time-limit",
        help="each solve's budget in CP-SAT's deterministic seconds, for reproducible trials; "
        "wall time differs with the machine's load (0.001 to 86400)",
        callback=_between(0.001, 86400.0),
    ),
]
GANTT_TYPES = (".png", ".svg", ".pdf")
JsonOpt = Annotated[bool, typer.Option("--json", help="print JSON instead of the table")]
StandinsOpt = Annotated[
    bool,
    typer.Option(
        "--standins", help="stand in for types the kitchen lacks (Flour, Chicken, ...) with similar objects"
    ),
]
GanttOpt = Annotated[Path | None, typer.Option("--gantt", help="write a Gantt chart (PNG/SVG/PDF)")]


def schedule_lines(schedule: Schedule, now: float = 0.0, problem: Problem | None = None) -> list[str]:
    """The schedule in the layout of the paper's logs; with `problem`, a task whose process
    runs on its own (cooking, toasting) says when its agent is free again."""
    if not schedule.has_solution:
        return [f"[Optimizer] No schedule (Status: {schedule.status}): {printable(schedule.reason)}"]
    lines = [
        f"[Optimizer] Solution found (Status: {schedule.status}, solver {schedule.solver}, "
        f"{schedule.solve_seconds * 1000:.1f} ms)."
    ]
    lines.append(
        f"--- Optimal Schedule (from t={now:.2f}s, Makespan: {schedule.makespan:.2f}s) ---"
        if schedule.status == "OPTIMAL"
        else f"--- Schedule (from t={now:.2f}s, Makespan: {schedule.makespan:.2f}s, "
        f"lower bound {schedule.lower_bound:.2f}s, gap {100 * (schedule.gap or 0.0):.1f} %) ---"
    )
    for e in sorted(schedule.entries, key=lambda e: (e.start, e.agent, e.task)):
        travel = f"  (travel {e.travel:.2f}s)" if e.travel > 0 else ""
        at = problem.free_of(e) if problem is not None and problem.find_task(e.task) is not None else e.end
        free = f"  (free at {at:.2f}s; it runs on its own)" if at < e.end else ""
        span = f"{e.start:.2f} → {e.end:.2f}"
        lines.append(f"- {printable(e.task)} | {printable(e.agent)} | {span}{travel}{free}")
    return lines


def _print_schedule(schedule: Schedule, problem: Problem, as_json: bool) -> None:
    if as_json:
        out.print_json(json.dumps(schedule.to_dict()))
        return
    _print_lines(schedule_lines(schedule, problem.now, problem))


def _print_lines(lines: list[str]) -> None:
    """Plain lines on stdout, as they are: rich (20-30 ms of `heron solve`'s start-up, 2 cores,
    2026) adds nothing to them, and would turn a ':name:' in an id into an emoji."""
    sys.stdout.write("".join(line + "\n" for line in lines))


def _explain(est: Estimate) -> None:
    from rich.table import Table

    table = Table(title="Why each task may go to each agent", show_lines=False)
    for col in ("task", "agent", "can?", "seconds", "why / where the time comes from"):
        table.add_column(col)
    for n in est.notes:
        parts = " + ".join(f"{label} {s:.2f}s" for label, s in n.parts)
        table.add_row(
            printable(n.task),
            printable(n.agent),
            "yes" if n.capable else "no",
            f"{n.seconds:.2f}" if n.seconds is not None else "-",
            printable(n.reason) + (f": {parts}" if parts else ""),
        )
    out.print(table)
    out.print(f"work area: {est.work_area}", markup=False)


@app.command()
def plan(
    goal: Annotated[str | None, typer.Argument(help='what to make, e.g. "make a salad"')] = None,
    graph: Annotated[Path | None, typer.Option("--graph", help="task graph JSON instead of a goal")] = None,
    scene: Annotated[
        str, typer.Option("--scene", help="bundled scene name or scene JSON path")
    ] = "FloorPlan1",
    agents: Annotated[Path | None, typer.Option("--agents", help="team file (JSON/YAML)")] = None,
    llm: Annotated[
        str | None, typer.Option("--llm", help="LLM model name (OpenAI-compatible server)")
    ] = None,
    human_doing: Annotated[
        str | None,
        typer.Option(
            "--human-doing",
            help="the sub-task the human is doing now (the steps before it are taken as done)",
        ),
    ] = None,
    solver: SolverOpt = "cpsat",
    time_limit: TimeOpt = 10.0,
    as_json: JsonOpt = False,
    gantt_path: GanttOpt = None,
    explain: Annotated[
        bool,
        typer.Option("--explain", help="say who may do what, and why (with --json: its 'explanation' field)"),
    ] = False,
    work_area: Annotated[str | None, typer.Option("--work-area", help="CounterTop id to gather at")] = None,
    standins: StandinsOpt = False,
) -> None:
    """Plan a goal (or a task graph file) in a scene: decompose, estimate, schedule.

    Exit code 0: a plan that runs as given; 1: no schedule; 2: bad input; 3: a schedule
    some of whose steps cannot run in the scene as given (a hand-written graph lacking a
    step or a dependency): it is printed below a WARNING naming each such step (in JSON:
    "runs_as_given": false and "problems").
    """
    if (goal is None) == (graph is None):
        raise HeronError('give either a GOAL ("make a salad") or --graph FILE, not both or neither')
    _check_gantt(gantt_path)
    common = dict(solver=solver, time_limit=time_limit, work_area=work_area, human_doing=human_doing)
    if graph is not None:
        result = api.plan_graph(graph, scene, agents, **common)
    else:
        result = api.plan(goal, scene, agents, llm=llm, standins=standins, **common)
    for note in result.notes:
        print(f"note: {printable(note)}", file=sys.stderr)
    if as_json:
        payload = result.to_dict()
        if explain:
            payload["explanation"] = _explanation(result.estimate)
        out.print_json(json.dumps(payload))
    else:
        if explain:
            _explain(result.estimate)
        _print_lines(_cannot_run_lines(result.problems))
        _print_lines(schedule_lines(result.schedule, result.problem.now, result.problem))
    _maybe_gantt(result.schedule, result.problem, gantt_path, as_json)
    _exit_for(result.schedule)
    if result.problems:
        raise typer.Exit(CANNOT_RUN_EXIT)


#: `heron plan`'s exit code when it found a schedule some of whose steps cannot run in the
#: scene as given (1: no schedule; 2: bad input). The plan is still printed, so that a script
#: can show it, but a script checking only the exit code never takes it for a success.
CANNOT_RUN_EXIT = 3


def _cannot_run_lines(problems: tuple[str, ...]) -> list[str]:
    """The warning printed above a schedule whose steps cannot all run as given."""
    if not problems:
        return []
    return [
        f"WARNING: this plan cannot run as given ({len(problems)} step(s) would fail; "
        f"exit code {CANNOT_RUN_EXIT}):",
        *(f"  ! {printable(p)}" for p in problems),
    ]


def _explanation(est: Estimate) -> dict:
    """`--explain` as JSON: the rows of the table `_explain` prints, and the work area."""
    return {
        "work_area": est.work_area,
        "rows": [
            {
                "task": n.task,
                "agent": n.agent,
                "capable": n.capable,
                "seconds": n.seconds,
                "reason": n.reason,
                "parts": [{"label": label, "seconds": s} for label, s in n.parts],
            }
            for n in est.notes
        ],
    }


@app.command()
def solve(
    file: Annotated[Path, typer.Argument(help="problem JSON (format in the README)")],
    solver: SolverOpt = "cpsat",
    time_limit: TimeOpt = 10.0,
    as_json: JsonOpt = False,
    gantt_path: GanttOpt = None,
) -> None:
    """Schedule a Problem file."""
    with _imports_without_gc():
        from heron.problem import load_problem
        from heron.schedule import SCHEDULERS
        from heron.schedule import solve as solve_problem

        SCHEDULERS.factory(solver)  # the solver's modules (a wrong name fails here as it would below)
    _check_gantt(gantt_path)
    problem = load_problem(file)
    schedule = solve_problem(problem, solver=solver, time_limit=time_limit)
    _print_schedule(schedule, problem, as_json)
    _maybe_gantt(schedule, problem, gantt_path, as_json)
    _exit_for(schedule)


@app.command()
def simulate(
    goal: Annotated[str, typer.Argument(help='what to make, e.g. "make a salad"')],
    scene: Annotated[
        str | None, typer.Option("--scene", help="scene name/path (default: the dish's benchmark scene)")
    ] = None,
    agents: Annotated[Path | None, typer.Option("--agents", help="team file (JSON/YAML)")] = None,
    seed: Annotated[int, typer.Option("--seed", help="seed of the human model", min=0)] = 0,
    mode: Annotated[
        str, typer.Option("--mode", help="none | pause | goal_change | decline | fatigue")
    ] = "none",
    time_limit: ReplanTimeOpt = 2.0,
    as_json: JsonOpt = False,
    gantt_path: GanttOpt = None,
    log: Annotated[Path | None, typer.Option("--log", help="write the event log (JSON lines)")] = None,
    standins: StandinsOpt = False,
    thor: Annotated[
        str | None,
        typer.Option("--thor", help="also act it out on AI2-THOR: ai2thor, or fake (HERON's stand-in)"),
    ] = None,
    store: Annotated[
        Path | None,
        typer.Option("--store", help="start from this calibration store and update it after the trial"),
    ] = None,
) -> None:
    """Run one simulated trial: plan, execute on the ground truth, verify, re-plan."""

    from heron.human import MODES

    if mode not in MODES:
        raise HeronError(f"unknown mode {mode!r}; use one of: {', '.join(MODES)}")
    _check_gantt(gantt_path)
    if log is not None:
        check_output_path(log, "--log")
    trial = api.simulate(
        goal,
        scene,
        agents,
        seed=seed,
        mode=mode,
        time_limit=time_limit,
        log=log,
        standins=standins,
        thor=thor,
        store=store,
    )
    _report_trial(trial.session, goal, as_json, gantt_path)


@app.command()
def replay(
    log: Annotated[Path, typer.Argument(help="event log written by `heron simulate --log`")],
    as_json: JsonOpt = False,
) -> None:
    """Re-run a logged session from its events and check it ends as logged."""
    session, header, differs = api.check_replay(log)
    _report_trial(session, header["goal"], as_json, None)
    if differs is not None:
        print(f"replay DIFFERS from the log {differs}", file=sys.stderr)
        raise typer.Exit(1)
    print("replay matches the log", file=sys.stderr)


def _report_trial(session, goal: str, as_json: bool, gantt_path: Path | None) -> None:
    from heron.trace import format_trace

    results = session.results()
    first = session.replans[0].schedule if session.replans else None
    if as_json:
        payload = {
            **results,
            "final_tasks": session.graph.ids(),
            "executed": [
                {"task": e.task, "agent": e.agent, "start": e.start, "end": e.end}
                for e in sorted(session.done.values(), key=lambda e: e.start)
            ],
            "replans": [
                {"time": r.time, "trigger": r.trigger, "count": r.count} for r in session.replans[1:]
            ],
        }
        out.print_json(json.dumps(payload))
    else:
        out.print(format_trace(session, goal), markup=False)
    if gantt_path is not None:
        from heron.problem import Entry, Schedule

        entries = tuple(
            Entry(task=e.task, agent=e.agent, start=e.start, end=e.end or e.start, travel=e.travel)
            for e in session.done.values()
        )
        executed = Schedule(
            status="FEASIBLE", makespan=results["final_makespan"], solver="executed", entries=entries
        )
        marks = [(r.time, f"re-plan {r.count}: {r.trigger}") for r in session.replans[1:]]
        from heron.viz import gantt

        written = gantt(
            executed,
            gantt_path,
            kinds={a.id: a.kind for a in session.team.agents},
            title=f"Executed: {goal} (makespan {results['final_makespan']:.2f} s)",
            marks=marks,
            called_off=tuple(
                Entry(task=e.task, agent=e.agent, start=e.start, end=e.end or e.start, travel=e.travel)
                for e in session.called_off
            ),
            unattended={
                e.task: (e.end or e.released) - e.released
                for e in session.done.values()
                if e.released is not None
            },
        )
        if not as_json:
            _print_lines([f"Gantt chart written to {written}"])
    if first is not None and not first.has_solution:
        # as `heron plan` does: the team cannot even start the goal (not a trial that went wrong)
        print(f"[Optimizer] No schedule (Status: {first.status}): {printable(first.reason)}", file=sys.stderr)
        raise typer.Exit(1)


ControllerOpt = Annotated[
    str, typer.Option("--controller", help="ai2thor (needs the ai2thor extra) | fake (HERON's stand-in)")
]


@app.command()
def export(
    goal: Annotated[str, typer.Argument(help='what to make, e.g. "make a salad"')],
    scene: Annotated[
        str, typer.Option("--scene", help="bundled scene name or scene JSON path")
    ] = "FloorPlan1",
    fmt: Annotated[str, typer.Option("--format", help="ai2thor")] = "ai2thor",
    output: Annotated[Path | None, typer.Option("--out", help="file to write (default: stdout)")] = None,
    work_area: Annotated[
        str | None, typer.Option("--work-area", help="CounterTop id to gather things on")
    ] = None,
    run: Annotated[bool, typer.Option("--run", help="also replay the stream on a controller")] = False,
    controller: ControllerOpt = "ai2thor",
    standins: StandinsOpt = False,
) -> None:
    """Plan a goal and write a replayable two-agent AI2-THOR action stream (header + steps)."""
    if fmt != "ai2thor":
        raise HeronError(f"unknown export format {fmt!r}; available: ai2thor")
    if output is not None:
        check_output_path(output, "--out")
    payload = api.export_ai2thor(goal, scene, work_area=work_area, standins=standins)
    text = json.dumps(payload, indent=2)
    if output is None and not run:
        out.print(text, markup=False)
    elif output is not None:
        write_atomic(output, text + "\n")
        actions = sum(1 for s in payload["steps"] if s["type"] == "action")
        out.print(f"{actions} controller.step payloads written to {output}", markup=False)
    if run:
        with _progress_bar(f"[{controller}] actions") as progress:
            outcome = api.replay_thor(payload, controller=controller, progress=progress)
        _report_replay(outcome, controller)


@app.command("replay-thor")
def replay_thor(
    file: Annotated[Path, typer.Argument(help="an export written by `heron export --format ai2thor`")],
    controller: ControllerOpt = "ai2thor",
    speed: Annotated[
        float,
        typer.Option(
            "--speed",
            help="replay this many times faster than the plan (0.001 to 1e6)",
            callback=_between(0.001, 1e6),
        ),
    ] = 1.0,
) -> None:
    """Replay an exported stream on an AI2-THOR controller, stopping at the first failed action."""
    with _progress_bar(f"[{controller}] actions") as progress:
        outcome = api.replay_thor(file, controller=controller, speed=speed, progress=progress)
    _report_replay(outcome, controller)


def _report_replay(outcome, controller: str) -> None:
    out.print(f"[{controller}] {outcome.summary()}", markup=False)
    if not outcome.ok:
        raise typer.Exit(1)


@app.command()
def bench(
    tasks: Annotated[str, typer.Option("--tasks", help="comma-separated: salad,baking,chicken,pasta")] = (
        "salad,baking,chicken,pasta"
    ),
    methods: Annotated[str, typer.Option("--methods", help="comma-separated methods (see README)")] = (
        "smart-llm,lip-llm,llamar,heron,heron-wo-pllm,heron-wo-milp,oracle"
    ),
    trials: Annotated[int, typer.Option("--trials", min=1, max=100_000)] = 20,
    backend: Annotated[str, typer.Option("--backend", help="serial | process | ray")] = "process",
    address: Annotated[str | None, typer.Option("--address", help="Ray cluster address")] = None,
    out_dir: Annotated[Path, typer.Option("--out", help="folder for results, tables and plots")] = Path(
        "out/bench"
    ),
    resume: Annotated[bool, typer.Option("--resume", help="continue the result store in --out")] = False,
    seed: Annotated[int, typer.Option("--seed", min=0)] = 0,
    llm: Annotated[str | None, typer.Option("--llm", help="decompose with this LLM (answers cached)")] = None,
    time_limit: ReplanTimeOpt = 1.0,
    workers: Annotated[
        int | None, typer.Option("--workers", help="processes (default: all cores)", min=1, max=1024)
    ] = None,
    modes: Annotated[
        str, typer.Option("--modes", help="uncertainty modes drawn per trial; add decline, fatigue")
    ] = "none,pause,goal_change",
    teams: Annotated[str, typer.Option("--teams", help="comma-separated teams, e.g. 1h1r,1h2r,2h1r,2h2r")] = (
        "1h1r"
    ),
    scenes: Annotated[
        str, typer.Option("--scenes", help="comma-separated kitchens; 'paper' = each task's paper kitchen")
    ] = "paper",
    warm: Annotated[
        int, typer.Option("--warm", min=0, help="also run warm: N training trials fill the calibration first")
    ] = 0,
) -> None:
    """Run the paper's benchmark (Table 1, Table 2) and write Markdown, CSV and plots to --out.

    --teams/--scenes: the generality grid, every task x kitchen x team, paired by seed across
    methods. --warm N: each cell runs cold (default priors) and warm (after N training trials).
    """
    from heron.experiment import Store, grid, run_grid

    if backend not in ("serial", "process", "ray"):
        raise HeronError(f"unknown --backend {backend!r}; use serial, process or ray")
    task_list, method_list, team_list, scene_list = _bench_names(tasks, methods, teams, scenes)
    _bench_folder(out_dir)
    store = Store(out_dir / "results.sqlite")
    mode_list = [m.strip() for m in modes.split(",") if m.strip()]
    kw = dict(
        seed=seed, llm=llm or "", time_limit=time_limit, teams=team_list, scenes=scene_list, modes=mode_list
    )
    specs = grid(task_list, method_list, trials, **kw)  # type: ignore[arg-type]
    if warm:
        specs += grid(task_list, method_list, trials, warm=warm, **kw)  # type: ignore[arg-type]
    started = time.perf_counter()
    with _progress_bar("trials", len(specs)) as update:
        run_grid(
            specs, store, backend=backend, resume=resume, address=address, workers=workers, progress=update
        )
    wall = time.perf_counter() - started
    _bench_report(store, out_dir, task_list, method_list, team_list, scene_list, llm or "", warm)
    out.print(f"{len(specs)} trials, wall time {wall:.1f} s (trials run in this call)", markup=False)


@contextlib.contextmanager
def _progress_bar(what: str, total: int | None = None) -> Iterator[Callable[[int, int], None]]:
    """A progress bar on stderr; yields the `progress(done, total)` callback that moves it.
    `total` None: the bar appears at the first call, which says it (so input that is refused
    before any work shows no empty bar above its error)."""
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    columns = ("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn())
    bar = Progress(*columns, TimeElapsedColumn(), console=Console(stderr=True))
    job = bar.add_task(what, total=total)
    if total is not None:
        bar.start()

    def move(done: int, of: int) -> None:
        if not bar.live.is_started:
            bar.start()
        bar.update(job, completed=done, total=of)

    try:
        yield move
    finally:
        bar.stop()


def _bench_names(
    tasks: str, methods: str, teams: str, scenes: str
) -> tuple[list[str], list[str], list[str], list[str]]:
    """The comma lists of `heron bench`, each name checked before any trial runs."""
    from heron.baselines import get_method
    from heron.experiment import check_teams, parse_team, trial_scene

    task_list, method_list = _names(tasks, "--tasks"), _names(methods, "--methods")
    team_list, scene_list = _names(teams, "--teams"), _names(scenes, "--scenes")
    for m in method_list:
        get_method(m)
    for team in team_list:
        parse_team(team)
    for t in task_list:
        for sc in scene_list:
            trial_scene(t, sc)
    check_teams(task_list, team_list, scene_list)
    return task_list, method_list, team_list, scene_list


def _bench_report(
    store,
    out_dir: Path,
    tasks: list[str],
    methods: list[str],
    teams: list[str],
    scenes: list[str],
    llm: str,
    warm: int,
) -> None:
    """Write and print Table 1/2 (first team and kitchen), the grid, estimation accuracy, oracle bugs."""
    from heron.report import (
        estimation_table,
        failed_cells,
        grid_table,
        oracle_bugs,
        paired,
        plots,
        table1,
        table2,
        team_table,
        write_csv,
    )

    cells = {
        k: v
        for k, v in store.cells(llm).items()
        if k[0] in tasks and k[1] in teams and k[2] in scenes and k[3] in (0, warm) and k[4] in methods
    }
    results = {(k[0], k[4]): v for k, v in cells.items() if k[1:4] == (teams[0], scenes[0], 0)}
    t1, t2 = table1(results, tasks, methods, llm), table2(results, tasks)
    if "heron" in methods:
        t1 += "\nHERON against each method, trial by trial (same seed):\n\n" + paired(results, tasks, methods)
    parts = [f"Table 1 ({teams[0]}, {scenes[0]} kitchens, cold start)\n\n" + t1]
    parts.append("Table 2: re-planning solve time, seconds, mean (max)\n\n" + t2)
    grid_md = ""
    for w in sorted({0, warm}):
        start = "cold start" if w == 0 else f"warm after {w} training trials"
        grid_md += f"\nGrid, {start}:\n\n" + grid_table(cells, methods, warm=w)
        if len(scenes) > 1:
            grid_md += f"\nBy task and team, the kitchens pooled, {start}:\n\n" + team_table(
                cells, methods, warm=w
            )
    est = estimation_table(cells, methods)
    bugs = oracle_bugs(cells, methods) + failed_cells(cells)
    parts += [grid_md, "Estimation accuracy (MAPE of duration estimates vs realised)\n\n" + est]
    if not any(b.startswith(("BUG", "NOT CHECKED")) for b in bugs):
        bugs.insert(0, "No trial beat the oracle.")
    parts.append("\n".join(bugs))
    write_atomic(out_dir / "table1.md", t1)
    write_atomic(out_dir / "table2.md", t2)
    write_atomic(out_dir / "grid.md", grid_md + "\n" + est + "\n" + "\n".join(bugs) + "\n")
    write_csv(results, out_dir / "table1.csv")
    written = plots(results, tasks, methods, out_dir)
    out.print("\n".join(parts), markup=False)
    out.print(
        f"Written to {out_dir}: table1.md, table1.csv, table2.md, grid.md, "
        + ", ".join(p.name for p in written),
        markup=False,
    )


def _names(text: str, option: str) -> list[str]:
    names = [t.strip() for t in text.split(",") if t.strip()]
    if not names:
        raise HeronError(f"{option} is empty; give comma-separated names")
    return list(dict.fromkeys(names))


def _bench_folder(folder: Path) -> None:
    """--out must be a folder HERON can write in (created if missing)."""
    if folder.exists() and not folder.is_dir():
        raise OutputPathError(f"--out {folder} is a file; bench writes several files into a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputPathError(f"--out {folder}: cannot create the folder: {exc.strerror or exc}") from None
    probe_folder(folder, "--out")


@calibration_app.command("show")
def calibration_show(store: StoreOpt = DEFAULT_STORE) -> None:
    """The learned factors per agent profile and verb (x physics estimate), with their spread."""
    import math

    from heron.learning import ALL_VERBS, SLOPE, CalibrationStore

    if not store.exists():
        out.print(f"{store}: no calibration yet (empty store); it fills as sessions run", markup=False)
        return
    rows = CalibrationStore(store).rows()
    from rich.table import Table

    title = (
        f"Calibration {store}: factor = exp(mean) x the physics estimate. Verb '*': the agent's own"
        f" factor (all its verbs); '{ALL_VERBS}': the kind's factor shared by its manipulation verbs;"
        f" '{SLOPE}': the kind's slope s (log(actual / estimate) gains s x log(estimate / pivot);"
        " 0: proportional); any other verb: that verb's factor for the kind"
    )
    table = Table(title=title)
    for col in ("profile", "verb", "kind", "factor or slope", "sd (log)", "observations", "sessions"):
        table.add_column(col)
    for profile, verb, kind, mean, sd, n, sessions in rows:
        value = f"s = {mean:+.3f}" if verb == SLOPE else f"{math.exp(mean):.3f}"
        table.add_row(profile, verb, kind, value, f"{sd:.3f}", str(n), str(sessions))
    out.print(table)


@calibration_app.command("reset")
def calibration_reset(
    store: StoreOpt = DEFAULT_STORE,
    profile: Annotated[str | None, typer.Option("--profile", help="forget only this profile")] = None,
) -> None:
    """Forget what was learned (everything, or one agent profile / agent kind)."""
    from heron.errors import closest_names
    from heron.learning import CalibrationStore

    if not store.exists():
        out.print(f"{store}: nothing to reset", markup=False)
        return
    calibration = CalibrationStore(store)
    removed = calibration.reset(profile)
    if profile is not None and not removed:
        known = sorted({row[0] for row in calibration.rows()})
        names = closest_names(profile, known) if known else "none"
        raise HeronError(f"{store} has no profile {profile!r}; its profiles: {names}")
    out.print(f"{removed} calibration rows removed from {store}", markup=False)


@app.command()
def serve(
    host: Annotated[str, typer.Option("--host", help="address to bind (loopback by default)")] = "127.0.0.1",
    port: Annotated[int, typer.Option("--port", min=1, max=65535)] = 8000,
    db: Annotated[Path, typer.Option("--db", help="SQLite event store")] = Path("heron.db"),
    speed: Annotated[
        float,
        typer.Option(
            "--speed", help="session seconds per real second (0.01 to 1000)", callback=_between(0.01, 1000.0)
        ),
    ] = 1.0,
    robot: Annotated[
        str,
        typer.Option("--robot", help="robot executor: 'simulated', a registered name, or module:Class"),
    ] = "simulated",
    agents: Annotated[Path | None, typer.Option("--agents", help="team file (JSON/YAML), one human")] = None,
    workers: Annotated[
        int | None, typer.Option("--workers", help="solver processes (default: one per core)", min=1, max=64)
    ] = None,
) -> None:
    """Serve the web console: a person works with a robot (simulated unless --robot); HERON re-plans live."""
    import os

    try:
        import uvicorn

        from heron.server.app import create_app
    except ImportError:
        raise HeronError("the console needs the 'web' extra: pip install 'heron-hrc[web]'") from None
    token = os.environ.get("HERON_TOKEN") or None
    if host not in ("127.0.0.1", "localhost", "::1") and not token:
        raise HeronError(f"binding to {host} exposes the console: set HERON_TOKEN to a secret first")
    sock = _listen_on(host, port)  # before the banner and the database: a busy port changes nothing
    try:
        executor, team = api.console_robot(robot, agents)
        login = " (log in with the token at /login)" if token else ""
        banner = f"HERON console on http://{host}:{port}/{login} (events in {db}, robot: {robot})"
        print(banner, file=sys.stderr)
        app_ = create_app(
            str(db), speed=speed, token=token, executor=executor, team=team, workers=workers, host=host
        )
        uvicorn.Server(uvicorn.Config(app_, host=host, port=port, log_level="warning")).run(sockets=[sock])
    finally:
        sock.close()


def _listen_on(host: str, port: int) -> socket.socket:
    """The console's socket, bound as uvicorn would bind it, or one line saying why it cannot be."""
    import errno
    import socket

    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            raise HeronError(
                f"port {port} on {host} is already in use (another console or server?); "
                f"choose a free one with --port, e.g. --port {port + 1 if port < 65535 else 8000}"
            ) from None
        raise HeronError(
            f"cannot listen on {host}:{port}: {exc.strerror or exc}; choose another --host or --port"
        ) from None
    return sock


def _check_gantt(path: Path | None) -> None:
    if path is not None:
        check_output_path(path, "--gantt", GANTT_TYPES)


def _maybe_gantt(schedule: Schedule, problem: Problem, path: Path | None, quiet: bool) -> None:
    if path is None or not schedule.has_solution:
        return
    from heron.viz import gantt

    processes = {e.task: e.end - free for e in schedule.entries if (free := problem.free_of(e)) < e.end}
    written = gantt(schedule, path, kinds={a.id: a.kind for a in problem.agents}, unattended=processes)
    if not quiet:
        _print_lines([f"Gantt chart written to {written}"])


def _exit_for(schedule: Schedule) -> None:
    if not schedule.has_solution:
        raise typer.Exit(1)


@scenes_app.callback()
def scenes(ctx: typer.Context) -> None:
    """List the bundled kitchens."""
    if ctx.invoked_subcommand is not None:
        return
    from rich.table import Table

    from heron.scene import bundled_scene_names, load_scene

    table = Table(title="Bundled AI2-THOR kitchens")
    for col in ("scene", "objects", "types", "grid points"):
        table.add_column(col)
    for name in bundled_scene_names():
        s = load_scene(name)
        table.add_row(name, str(len(s.objects)), str(len(s.types())), str(len(s.reachable_positions)))
    out.print(table)


@scenes_app.command("show")
def scenes_show(name: Annotated[str, typer.Argument(help="scene name or path")]) -> None:
    """List a scene's objects by type, with positions and flags."""
    from heron.scene import load_scene

    s = load_scene(name)
    from rich.table import Table

    table = Table(title=f"{s.name}: {len(s.objects)} objects")
    for col in ("type", "id", "x", "y", "z", "flags", "in"):
        table.add_column(col)
    for obj in sorted(s.objects, key=lambda o: (o.type, o.id)):
        p = obj.position
        table.add_row(
            obj.type,
            obj.id,
            f"{p.x:.2f}",
            f"{p.y:.2f}",
            f"{p.z:.2f}",
            ", ".join(obj.flags()),
            ", ".join(r.split("|")[0] for r in obj.parent_receptacles),
        )
    out.print(table)


def _usage_error_classes() -> tuple[type[BaseException], ...]:
    """The click exception classes typer raises: its vendored copy (typer >= 0.25) and/or click
    (only if loaded: an exception of a module nobody imported cannot be raised; importing
    click took 10-20 ms of every run)."""
    classes: list[type[BaseException]] = []
    try:
        from typer._click.exceptions import ClickException as Vendored

        classes.append(Vendored)
    except ImportError:  # typer before it vendored click
        pass
    click = sys.modules.get("click")
    if click is not None:
        classes.append(click.ClickException)
    return tuple(classes)


def _fail(message: str, code: int = 2) -> NoReturn:
    """One line on stderr (control characters escaped, so it stays one line) and exit `code`."""
    print(f"error: {printable(message)}", file=sys.stderr)
    sys.exit(code)


def _usage_message(exc: BaseException) -> str:
    ctx = getattr(exc, "ctx", None)
    text = exc.format_message() if hasattr(exc, "format_message") else str(exc)
    if type(exc).__name__ == "NoArgsIsHelpError" or not text:
        text = "missing a command" if ctx is None or ctx.parent is None else "missing arguments"
        text += f"; commands: {', '.join(sorted(app_commands()))}"
    where = getattr(ctx, "command_path", None) or "heron"
    return f"{text} (see '{where} --help')"


def app_commands() -> list[str]:
    """Names of the top-level commands, for the usage hint."""
    groups = [g.name for g in app.registered_groups if g.name]  # scenes, calibration
    return [c.name or c.callback.__name__ for c in app.registered_commands if c.callback] + groups


def main(argv: list[str] | None = None) -> None:
    """Entry point: usage and input errors become one line on stderr and exit code 2."""
    # At exit, no last garbage collection over the hundreds of thousands of objects the
    # imports made (pydantic's schemas, OR-Tools, numpy): 50-60 ms of the 0.5 s `heron
    # solve` took (2 cores, 2026). Exit handlers still run and files are still closed.
    atexit.unregister(gc.freeze)
    atexit.register(gc.freeze)
    try:
        code = app(args=argv, prog_name="heron", standalone_mode=False)
    except HeronError as exc:
        _fail(str(exc))
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except (typer.Abort, KeyboardInterrupt):
        print("aborted", file=sys.stderr)
        sys.exit(130)
    except _usage_error_classes() as exc:  # evaluated only once an exception is raised
        exit_code = getattr(exc, "exit_code", 2)
        _fail(_usage_message(exc), 2 if exit_code in (1, 2) else exit_code)
    except OSError as exc:  # a file vanished or a disk filled between the checks and the write
        _fail(f"{exc.filename or 'file'}: {exc.strerror or exc}")
    except ValueError as exc:  # pydantic's ValidationError; pydantic is not imported for --help
        from pydantic import ValidationError

        if not isinstance(exc, ValidationError):
            raise
        _fail(format_validation_error(exc, "invalid input"))
    if isinstance(code, int) and code:
        sys.exit(code)


__all__ = ["app", "main", "schedule_lines"]


if __name__ == "__main__":
    main()
