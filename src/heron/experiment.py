"""The benchmark runner: a grid of (task, team, kitchen, method, trial), resumable, on any backend.

Per-trial seeds come from `numpy.random.SeedSequence(seed).spawn(trials)`: trial i
of every method, team, kitchen and backend sees the same humans (paired comparison), and
its uncertainty mode is drawn from the same child among `modes` (the paper's three by
default; `decline` and `fatigue` go beyond the paper), and the same grid gives the same
numbers serially, in a process pool, or on Ray. Results are appended to an SQLite file
(WAL) as trials finish, so an interrupted run resumes where it stopped (`resume=True`)
and nothing finished is lost.

Cold start: every trial's duration learner starts from the default priors. Warm
(`warm=N`): first N training trials of HERON on other seeds (cycling the grid's tasks)
fill a calibration store per (team, kitchen), one after the other as a deployment
learns its people and robots over days; every method's test trials then start from
that same store (read-only, so test trials stay independent and parallel).
"""

from __future__ import annotations

import json
import logging
import os
import re
import sqlite3
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from dataclasses import replace as dc_replace
from functools import cache
from pathlib import Path

import numpy as np

from heron.agents import Team, default_human, default_robot
from heron.baselines import get_method
from heron.errors import HeronError
from heron.learning import CalibrationStore, Gaussian
from heron.scene import Scene
from heron.tasks import TaskGraph

log = logging.getLogger(__name__)

#: The paper's uncertainty modes (the default grid); heron.human.MODES lists every mode.
MODES = ("none", "pause", "goal_change")
DEFAULT_TASKS = ("salad", "baking", "chicken", "pasta")
DEFAULT_METHODS = ("smart-llm", "lip-llm", "llamar", "heron", "heron-wo-pllm", "heron-wo-milp", "oracle")


PAPER_SCENE = "paper"


@dataclass(frozen=True)
class TrialSpec:
    task: str
    method: str
    trial: int
    seed: int
    mode: str
    llm: str = ""
    time_limit: float = 1.0
    team: str = "1h1r"
    scene: str = PAPER_SCENE
    warm: int = 0

    @property
    def key(self) -> tuple:
        return (self.task, self.method, self.trial, self.llm, self.team, self.scene, self.warm)


def parse_team(code: str) -> Team:
    """`2h1r` -> two humans (human1, human2) and one robot (robot); one of a kind keeps the plain id."""
    match = re.fullmatch(r"(\d+)h(\d+)r", code.strip())
    if not match or (int(match[1]) + int(match[2])) == 0 or int(match[1]) > 9 or int(match[2]) > 9:
        raise HeronError(f"bad team {code!r}: write humans and robots as e.g. 1h1r, 2h1r, 2h2r (0-9 each)")
    humans, robots = int(match[1]), int(match[2])
    hs = [default_human("human" if humans == 1 else f"human{i + 1}") for i in range(humans)]
    rs = [default_robot("robot" if robots == 1 else f"robot{i + 1}") for i in range(robots)]
    return Team(agents=(*hs, *rs))


def trial_scene(task: str, scene: str) -> Scene:
    """The task's paper kitchen (`paper`) or the named one, stand-ins relabelled."""
    from heron.api import benchmark_scene

    return benchmark_scene(task, None if scene == PAPER_SCENE else scene)


def check_teams(tasks: Iterable[str], teams: Iterable[str], scenes: Iterable[str]) -> None:
    """Refuse a team that cannot do a task (a robot-only team and a slice) before any trial
    runs: its trials would all fail, and fail alike for every method."""
    from heron.estimate import nobody_can
    from heron.estimate.physics import PhysicsEstimator

    for task in tasks:
        for scene in scenes:
            graph, sc = _recipe_graph(task, scene)
            for team in teams:
                est = PhysicsEstimator().estimate(graph.reduced(), sc, parse_team(team))
                fix = f"drop {team} from --teams, or {task} from --tasks (a team with a human can, e.g. 1h1r)"
                if why := nobody_can(est, fix=fix):
                    where = "its paper kitchen" if scene == PAPER_SCENE else scene
                    raise HeronError(f"team {team} cannot do {task} in {where}: {why}")


def grid(
    tasks: Iterable[str],
    methods: Iterable[str],
    trials: int,
    seed: int = 0,
    llm: str = "",
    time_limit: float = 1.0,
    modes: Iterable[str] = MODES,
    teams: Iterable[str] = ("1h1r",),
    scenes: Iterable[str] = (PAPER_SCENE,),
    warm: int = 0,
) -> list[TrialSpec]:
    """Every (task, team, kitchen, method, trial), seeds and uncertainty modes drawn from `seed`."""
    from heron.human import MODES as KNOWN

    choice = tuple(modes)
    unknown = [m for m in choice if m not in KNOWN]
    if unknown or not choice:
        raise HeronError(f"unknown mode {unknown[0] if unknown else ''!r}; use some of: {', '.join(KNOWN)}")
    children = np.random.SeedSequence(seed).spawn(trials)
    seeds = [int(c.generate_state(1)[0]) for c in children]
    drawn = [choice[int(np.random.default_rng(c).integers(len(choice)))] for c in children]
    return [
        TrialSpec(t, m, i, seeds[i], drawn[i], llm, time_limit, team, scene, warm)
        for team in teams
        for scene in scenes
        for t in tasks
        for m in methods
        for i in range(trials)
    ]


def training_seeds(seed: int, n: int) -> list[int]:
    """Seeds of the warm-up trials: another branch of the seed tree than the test trials."""
    return [int(c.generate_state(1)[0]) for c in np.random.SeedSequence([seed, 1]).spawn(n)]


def train_priors(
    tasks: list[str], team: str, scene: str, n: int, seed: int, time_limit: float, path: str
) -> dict[str, Gaussian]:
    """Run n HERON trials on training seeds one after the other, each updating the store at `path`."""
    from heron.simulate import simulate

    store = CalibrationStore(path)
    for i, s in enumerate(training_seeds(seed, n)):
        task = tasks[i % len(tasks)]
        graph, sc = _graph(task, scene, "", None)
        method = get_method("heron")
        method = dc_replace(method, config=method.config.replace(time_limit=time_limit))
        mode = MODES[int(np.random.default_rng(s).integers(len(MODES)))]
        trial = simulate(graph, sc, parse_team(team), seed=s, mode=mode, method=method, priors=store.priors())  # type: ignore[arg-type]
        store.update(trial.session.learner)  # type: ignore[arg-type]
    return store.priors()


def _graph(task: str, scene: str, llm: str, cache_path: str | None) -> tuple[TaskGraph, Scene]:
    if not llm:
        return _recipe_graph(task, scene)
    from heron.api import benchmark_task
    from heron.decompose.llm import LLMDecomposer
    from heron.llm import LLMClient

    sc = trial_scene(task, scene)
    cache = SqliteCache(cache_path) if cache_path else None
    client = LLMClient(model=llm, cache=cache)
    decomposer = LLMDecomposer(model=llm, client=client)
    graph = decomposer.decompose(benchmark_task(task)["goal"], sc)
    for note in decomposer.notes:  # the decomposer only records its notes: said here, once
        log.warning("%s on %s: %s", task, scene, note)
    return graph, sc


@cache
def _recipe_graph(task: str, scene: str) -> tuple[TaskGraph, Scene]:
    """The kitchen and the recipe's graph of a task: deterministic, so made once a process
    (both are frozen; every trial of the task shares them)."""
    from heron.api import benchmark_task
    from heron.decompose.recipes import RecipeDecomposer

    sc = trial_scene(task, scene)
    return RecipeDecomposer().decompose(benchmark_task(task)["goal"], sc), sc


def run_trial(spec: TrialSpec, cache_path: str | None = None, priors: dict | None = None) -> dict:
    """One trial (top-level and picklable: process pools and Ray call it)."""
    from heron.schedule.cpsat import GUARD_REASON
    from heron.simulate import simulate

    graph, scene = _graph(spec.task, spec.scene, spec.llm, cache_path)
    method = get_method(spec.method)
    method = dc_replace(method, config=method.config.replace(time_limit=spec.time_limit))
    beliefs = {k: Gaussian.model_validate(v) for k, v in (priors or {}).items()}
    trial = simulate(
        graph,
        scene,
        parse_team(spec.team),
        seed=spec.seed,
        mode=spec.mode,  # type: ignore[arg-type]
        method=method,
        priors=beliefs,
    )
    res = trial.results()
    res["solve_times"] = [(r.count, r.schedule.solve_seconds) for r in trial.session.replans]
    res["cut_by_guard"] = sum(r.schedule.reason == GUARD_REASON for r in trial.session.replans)
    res["executed"] = [
        {"task": e.task, "agent": e.agent, "start": e.start, "end": e.end}
        for e in sorted(trial.session.done.values(), key=lambda e: e.start)
    ]
    res["replans"] = [{"time": r.time, "trigger": r.trigger} for r in trial.session.replans[1:]]
    res["kinds"] = {a.id: a.kind for a in trial.session.team.agents}
    return res


class Store:
    """Trial results in SQLite, one row per (task, method, trial, llm, team, kitchen, warm-up)."""

    COLUMNS = "task, method, trial, llm, team, scene, warm"

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        try:
            with self._connect() as db:
                check = db.execute("PRAGMA quick_check").fetchone()
                if check is None or check[0] != "ok":
                    raise sqlite3.DatabaseError(check[0] if check else "no answer")
                db.execute("PRAGMA journal_mode=WAL")
                db.execute(
                    "CREATE TABLE IF NOT EXISTS trials (task TEXT, method TEXT, trial INTEGER, llm TEXT, "
                    "team TEXT, scene TEXT, warm INTEGER, seed INTEGER, mode TEXT, result TEXT, "
                    f"PRIMARY KEY ({self.COLUMNS}))"
                )
                columns = {row[1] for row in db.execute("PRAGMA table_info(trials)")}
                if "warm" not in columns:
                    raise HeronError(f"result store {self.path} is from an older HERON; choose another --out")
                db.execute("CREATE TABLE IF NOT EXISTS llm_cache (key TEXT PRIMARY KEY, answer TEXT)")
                db.execute(
                    "CREATE TABLE IF NOT EXISTS priors (team TEXT, scene TEXT, warm INTEGER, beliefs TEXT, "
                    "PRIMARY KEY (team, scene, warm))"
                )
                db.execute(f"SELECT {self.COLUMNS}, seed, mode, result FROM trials LIMIT 1")
        except sqlite3.DatabaseError as exc:
            raise HeronError(
                f"{self.path} is not a readable HERON result store ({exc}); "
                "move it away or choose another --out"
            ) from None

    def _connect(self) -> sqlite3.Connection:
        return sqlite3.connect(self.path, timeout=30)

    def done_keys(self) -> set[tuple]:
        with self._connect() as db:
            return {tuple(r) for r in db.execute(f"SELECT {self.COLUMNS} FROM trials")}

    def add(self, spec: TrialSpec, result: dict) -> None:
        with self._connect() as db:
            db.execute(
                "INSERT OR REPLACE INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (*spec.key, spec.seed, spec.mode, json.dumps(result)),
            )

    def priors(self, team: str, scene: str, warm: int) -> dict | None:
        """The trained priors of a warm-up group, if already trained (resume)."""
        with self._connect() as db:
            row = db.execute(
                "SELECT beliefs FROM priors WHERE team = ? AND scene = ? AND warm = ?", (team, scene, warm)
            ).fetchone()
        return json.loads(row[0]) if row else None

    def save_priors(self, team: str, scene: str, warm: int, beliefs: dict) -> None:
        with self._connect() as db:
            db.execute(
                "INSERT OR REPLACE INTO priors VALUES (?, ?, ?, ?)", (team, scene, warm, json.dumps(beliefs))
            )

    def cells(self, llm: str = "") -> dict[tuple, list[dict]]:
        """{(task, team, scene, warm, method): results in trial order}."""
        out: dict[tuple, list[dict]] = {}
        with self._connect() as db:
            rows = db.execute(
                "SELECT task, team, scene, warm, method, result FROM trials WHERE llm = ? "
                "ORDER BY task, team, scene, warm, method, trial",
                (llm,),
            ).fetchall()
        for task, team, scene, warm, method, result in rows:
            out.setdefault((task, team, scene, warm, method), []).append(json.loads(result))
        return out

    def results(
        self, llm: str = "", team: str = "1h1r", scene: str = PAPER_SCENE, warm: int = 0
    ) -> dict[tuple[str, str], list[dict]]:
        """{(task, method): results} of one team, kitchen and warm-up (Table 1's layout)."""
        return {(k[0], k[4]): v for k, v in self.cells(llm).items() if k[1:4] == (team, scene, warm)}


class SqliteCache:
    """LLM answers keyed by (model, prompt) in the result store (a MutableMapping)."""

    def __init__(self, path: str) -> None:
        self.path = path
        Store(path)

    def __contains__(self, key: object) -> bool:
        with sqlite3.connect(self.path, timeout=30) as db:
            return db.execute("SELECT 1 FROM llm_cache WHERE key = ?", (key,)).fetchone() is not None

    def __getitem__(self, key: str) -> str:
        with sqlite3.connect(self.path, timeout=30) as db:
            row = db.execute("SELECT answer FROM llm_cache WHERE key = ?", (key,)).fetchone()
        if row is None:
            raise KeyError(key)
        return row[0]

    def __setitem__(self, key: str, value: str) -> None:
        with sqlite3.connect(self.path, timeout=30) as db:
            db.execute("INSERT OR REPLACE INTO llm_cache VALUES (?, ?)", (key, value))


def run_grid(
    specs: list[TrialSpec],
    store: Store,
    backend: str = "process",
    resume: bool = False,
    address: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> None:
    """Run every spec not yet in the store (all of them unless `resume`), saving as they finish."""
    if backend not in ("serial", "process", "ray"):
        raise HeronError(f"unknown backend {backend!r}; use serial, process or ray")
    if not resume and store.done_keys():
        raise HeronError(
            f"result store {store.path} already has trials; pass --resume to continue it, "
            "or choose another --out"
        )
    done = store.done_keys()
    todo = [s for s in specs if s.key not in done]
    total, finished = len(specs), len(specs) - len(todo)
    if progress:
        progress(finished, total)
    cache = store.path if any(s.llm for s in todo) else None
    priors = warm_priors(todo, store)
    jobs = [(spec, (spec, cache, priors.get((spec.team, spec.scene, spec.warm)))) for spec in todo]

    def save(spec: TrialSpec, result: dict) -> None:
        nonlocal finished
        store.add(spec, result)
        finished += 1
        if progress:
            progress(finished, total)

    if backend == "serial":
        for spec, args in jobs:
            save(spec, run_trial(*args))
    elif backend == "process":
        _run_processes(jobs, workers, save)
    else:
        _run_ray(jobs, address, workers, save)


Job = tuple[TrialSpec, tuple[TrialSpec, str | None, dict | None]]


def _run_processes(jobs: list[Job], workers: int | None, save: Callable[[TrialSpec, dict], None]) -> None:
    """Trials in local worker processes, each saved as it finishes."""
    from concurrent.futures import ProcessPoolExecutor, as_completed

    with ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1) as pool:
        futures = {pool.submit(run_trial, *args): spec for spec, args in jobs}
        try:
            for fut in as_completed(futures):
                save(futures[fut], fut.result())
        except BaseException:  # a trial that raises stops the run now (not after every other trial)
            pool.shutdown(wait=True, cancel_futures=True)
            raise


def _run_ray(
    jobs: list[Job], address: str | None, workers: int | None, save: Callable[[TrialSpec, dict], None]
) -> None:
    """Trials as Ray tasks (a local Ray, or the cluster at `address`), each saved as it finishes."""
    try:
        import ray
    except ImportError:
        raise HeronError("the ray backend needs the 'ray' extra: pip install 'heron-hrc[ray]'") from None
    if not ray.is_initialized():
        ray.init(address=address) if address else ray.init(num_cpus=workers or os.cpu_count())
    remote = ray.remote(run_trial)
    pending = {remote.remote(*args): spec for spec, args in jobs}
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            save(pending.pop(ref), ray.get(ref))


def warm_priors(specs: list[TrialSpec], store: Store) -> dict[tuple[str, str, int], dict]:
    """Train (or reload) the calibration of every warm (team, kitchen) group the specs need."""
    out = {}
    for team, scene, warm in sorted({(s.team, s.scene, s.warm) for s in specs if s.warm > 0}):
        saved = store.priors(team, scene, warm)
        if saved is None:
            group = [s for s in specs if (s.team, s.scene, s.warm) == (team, scene, warm)]
            tasks = sorted({s.task for s in group})
            cal = str(Path(store.path).with_suffix(f".calibration-{team}-{scene}-{warm}.sqlite"))
            Path(cal).unlink(missing_ok=True)
            beliefs = train_priors(tasks, team, scene, warm, group[0].seed, group[0].time_limit, cal)
            saved = {k: g.model_dump() for k, g in beliefs.items()}
            store.save_priors(team, scene, warm, saved)
        out[team, scene, warm] = saved
    return out
