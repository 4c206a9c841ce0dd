"""Simulated trials: the Session driven by a SimPy clock, the world and the human on the truth.

The planner sees its estimates; the simulation runs on the ground truth: the
paper's Table 3 reference durations for pickup, put on/in, open and close, the
physics estimate for the rest, each human's speed multiplier and pause from the
human model (Algorithm 1), physics travel, and the true capability map. Agents start
a task when its predecessors are done and they are free (event-triggered), or at the
planned time (time-triggered, for static baselines). An event-triggered agent whose next
task still waits for its predecessors walks to it meanwhile, as the plan assumes. In
decline mode the person may say "not me" to a task as it comes up (and answers the
session's question, if nobody else can do it, by the human model's `decline_answer`); in
fatigue mode they slow down. A task with an unattended part (cooking) holds its agent
for the attended part only; the process then ends by itself.
"""

from __future__ import annotations

import contextlib
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import simpy

from heron.agents import Team, default_team
from heron.baselines import Method, get_method
from heron.data_tables import data_table
from heron.decompose import DECOMPOSERS
from heron.decompose.goals import read_goal
from heron.errors import HeronError, SimulationError
from heron.estimate import ESTIMATORS, Estimator
from heron.estimate.physics import PhysicsEstimator
from heron.estimate.reference import reference_seconds
from heron.executors import ExecutionResult, RobotExecutor, end_blocking, run_blocking
from heron.grounding import ground_graph
from heron.human import HUMAN_MODELS, HumanBehaviour, HumanParams, Mode, TaskDraw, goal_change_utterance
from heron.learning import DurationLearner, Gaussian, HierarchicalLearner, NullLearner
from heron.scene import Scene
from heron.session import Session, SessionConfig
from heron.tasks import GoalSpec, SubTask, TaskGraph

#: A trial never runs longer than this many times its first plan (nor hangs).
MAX_TIME_FACTOR = 20.0


@dataclass
class GroundTruth:
    """True durations, travel and capability for one scene and team."""

    graph: TaskGraph
    scene: Scene
    team: Team
    _physics: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.refresh(self.graph)

    def refresh(self, graph: TaskGraph) -> None:
        """Re-derive the truth for a (changed) task graph."""
        est = PhysicsEstimator().estimate(graph, self.scene, self.team)
        self._physics = {t.id: t for t in est.problem.tasks}
        self.problem = est.problem
        self.reasons = {(n.task, n.agent): n.reason for n in est.notes if not n.capable}

    def duration(self, task: str, agent: str) -> float | None:
        """True seconds of `task` for `agent` before human variability; None if incapable."""
        ptask = self._physics.get(task)
        if ptask is None or agent not in ptask.duration:
            return None
        ref = reference_seconds(SubTask.parse(task).verb)
        return ref if ref is not None else ptask.duration[agent]

    def end_location(self, task: str, otherwise: str | None) -> str | None:
        """Where an agent is after `task` (`otherwise` for a task the truth does not know)."""
        return self.problem.task(task).end_location if task in self._physics else otherwise

    def knows(self, task: str) -> bool:
        return task in self._physics

    def holder(self, task: str, session: Session) -> str | None:
        """The running task holding a unary resource `task` needs (the knife, an appliance), if any.

        Physically nobody can slice while another person holds the one knife, whatever a
        plan says: every method waits for it. A process left running (a pot on the
        burner) holds its resources too.
        """
        ptask = self._physics.get(task)
        needs = set(ptask.resources) if ptask else set()
        for ex in [*session.running.values(), *session.processes.values()]:
            other = self._physics.get(ex.task)
            if other is not None and needs & set(other.resources):
                return ex.task
        return None

    def unattended(self, task: str) -> float:
        """Seconds at the end of `task` that run on their own (cooking): the agent is free."""
        ptask = self._physics.get(task)
        return ptask.unattended if ptask is not None else 0.0

    def travel(self, agent: str, origin: str | None, task: str) -> float:
        ptask = self._physics.get(task)
        return self.problem.travel_time(agent, origin, ptask.start_location if ptask else None)


@dataclass
class Trial:
    session: Session
    seed: int
    mode: Mode
    kappa: dict[str, float]
    #: The registry name and options of the estimator the Session planned with, and the
    #: priors its duration learner started from: what replay needs to rebuild it.
    estimator: str = "physics"
    estimator_options: dict[str, Any] = field(default_factory=dict)
    priors: dict[str, Gaussian] = field(default_factory=dict)

    def results(self) -> dict:
        return self.session.results()

    def log_header(self, goal: str, **extra: Any) -> dict[str, Any]:
        """The event-log header that lets `heron.replay` rebuild this trial's Session."""
        s = self.session
        graph = s.initial_graph
        return {
            "goal": goal,
            "scene": s.scene.name,
            "seed": self.seed,
            "mode": self.mode,
            **extra,
            "team": s.team.model_dump(mode="json"),
            "config": s.config.model_dump(mode="json"),
            "estimator": {"name": self.estimator, "options": self.estimator_options},
            "priors": {name: g.model_dump() for name, g in self.priors.items()},
            "learner": "none" if isinstance(s.learner, NullLearner) else "hierarchical",
            "graph": {
                **graph.to_paper_json(),
                "goal": graph.goal.model_dump(mode="json") if graph.goal else None,
            },
        }


def simulate(
    graph: TaskGraph,
    scene: Scene,
    team: Team | None = None,
    seed: int = 0,
    mode: Mode = "none",
    config: SessionConfig | None = None,
    method: Method | None = None,
    executor: RobotExecutor | None = None,
    human: HumanParams | None = None,
    executor_agents: Literal["robots", "all"] = "robots",
    human_model: str = "paper",
    priors: dict[str, Gaussian] | None = None,
) -> Trial:
    """Run one trial to the end and return it (the Session holds log, replans, results).

    `method` (default HERON) chooses the estimator, scheduler and re-planning policy;
    every method sees the same human draws for the same seed. `executor`, if given,
    carries out every robot task as it starts (with `executor_agents="all"` the
    simulated people's tasks too, e.g. as a second AI2-THOR agent); a failure it
    reports goes to the Session like any failed step. `human` sets the human
    model's parameters (default: the paper's Algorithm 1 plus `data/human_behaviour.yaml`);
    `human_model` names the model in `heron.human.HUMAN_MODELS`. Every method starts its
    duration learner from the same `priors` (e.g. a calibration store's); the oracle's
    result is the best of its full-knowledge candidates (`oracle_trial`).
    """
    setup = _Setup(
        team or default_team(),
        seed,
        mode,
        human or HumanParams(),
        human_model,
        executor,
        executor_agents,
        priors or {},
    )
    method = method or get_method("heron")
    config = config or method.config
    if method.knows_future and method.estimator == "truth":
        return oracle_trial(graph, scene, config, method, setup)
    return _trial(graph, scene, config, method, setup)


def goal_change_for(goal: GoalSpec | None) -> str:
    """What the simulated person says to change `goal`: the line of `data/goal_changes.yaml`
    for its dish, or for the one dish its utterance names (an LLM's graph is named by the
    whole utterance, "to make a salad"). None for it is an error, never a silent no-op."""
    dish = goal.dish if goal is not None else None
    line = goal_change_utterance(dish) if dish else None
    if line is None and goal is not None:
        with contextlib.suppress(HeronError):
            dish = read_goal(goal.utterance or goal.dish).dish
            line = goal_change_utterance(dish)
    if line is None:
        known = ", ".join(data_table("goal_changes.yaml"))
        raise SimulationError(
            f"mode goal_change: no goal change is known for {dish or 'a graph without a goal'!r} "
            f"(heron/data/goal_changes.yaml has one per dish: {known}); use another --mode or add a line"
        )
    return line


@dataclass(frozen=True)
class _Setup:
    """What one simulated trial is run with, besides the graph, scene, config and method."""

    team: Team
    seed: int
    mode: Mode
    human: HumanParams
    human_model: str
    executor: RobotExecutor | None
    executor_agents: Literal["robots", "all"]
    priors: dict[str, Gaussian]


def _trial(graph: TaskGraph, scene: Scene, config: SessionConfig, method: Method, setup: _Setup) -> Trial:
    """One closed-loop trial."""
    team, seed, mode = setup.team, setup.seed, setup.mode
    executor, executor_agents = setup.executor, setup.executor_agents
    models = _human_models(team, seed, mode, setup.human, setup.human_model)
    options: dict[str, Any] = {}
    if method.estimator == "truth":
        options = {"kappa": {h: m.kappa for h, m in models.items()}}
    estimator: Estimator = ESTIMATORS.create(method.estimator, **options)
    if method.knows_future and mode == "goal_change":
        line = goal_change_for(graph.goal)
        graph = DECOMPOSERS.create("recipes").decompose(line, scene, current=graph.goal)
    truth = GroundTruth(graph=graph, scene=scene, team=team)
    learner: DurationLearner = (
        HierarchicalLearner.for_team(team, setup.priors) if method.learns else NullLearner()
    )
    if executor is not None:  # an executor carries a task out whole as it starts: none is called off
        config = config.replace(call_off_unneeded=False)
    session = Session(
        scene=scene, team=team, graph=graph, config=config, estimator=estimator, learner=learner
    )
    env = simpy.Environment()
    horizon = MAX_TIME_FACTOR * max(session.schedule.makespan or 60.0, 60.0)
    run = _Run(env, session, truth, models, method, executor, executor_agents, horizon, len(team.agents))
    for agent in team.agents:
        run.procs[agent.id] = env.process(AgentProcess(agent.id, agent.kind, run).process())
    env.run(until=horizon)
    kappa = {h: m.kappa for h, m in models.items()}
    return Trial(session, seed, mode, kappa, method.estimator, options, dict(setup.priors))


def _human_models(
    team: Team, seed: int, mode: Mode, params: HumanParams, name: str
) -> dict[str, HumanBehaviour]:
    """One seeded model per person; the decline streams are spawned after Algorithm 1's."""
    root = np.random.SeedSequence(seed)
    humans = [a.id for a in team.agents if a.kind == "human"]
    streams = root.spawn(len(humans))
    decline_streams = root.spawn(len(humans))  # spawned after: Algorithm 1's streams are unchanged
    factory = HUMAN_MODELS.factory(name)
    return {
        h: factory(
            rng=np.random.default_rng(s), mode=mode, params=params, decline_rng=np.random.default_rng(d)
        )
        for h, s, d in zip(humans, streams, decline_streams, strict=True)
    }


@dataclass
class _Run:
    """What the agent processes of one trial share: the clock, the Session, the truth."""

    env: simpy.Environment
    session: Session
    truth: GroundTruth
    models: dict[str, HumanBehaviour]
    method: Method
    executor: RobotExecutor | None
    executor_agents: Literal["robots", "all"]
    horizon: float
    alive: int  # agents whose process has not ended
    waiting: int = 0  # agents waiting for the plan to change
    changed: simpy.Event = field(init=False)
    graph_ids: tuple[str, ...] = field(init=False)
    #: Each busy person's draw, and whether their pause has begun (for xi1 reports).
    current: dict[str, tuple[TaskDraw, bool]] = field(default_factory=dict)
    #: Each agent's SimPy process: a task a goal change calls off is interrupted.
    procs: dict[str, simpy.Process] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.changed = self.env.event()
        self.graph_ids = tuple(self.session.graph.ids())

    def notify(self, keep_waiting: bool = False) -> None:
        """Wake every waiting agent (they re-read the plan); `keep_waiting`: nothing can move."""
        old, self.changed = self.changed, self.env.event()
        if not keep_waiting:
            self.waiting = 0
        if not old.triggered:
            old.succeed()

    def sync_truth(self) -> None:
        """Re-derive the truth after the goal (and so the graph) changed."""
        if tuple(self.session.graph.ids()) != self.graph_ids:
            self.truth.refresh(self.session.graph)
            self.graph_ids = tuple(self.session.graph.ids())


@dataclass
class AgentProcess:
    """One agent of a trial: take the next planned task, drive there, do it, report."""

    agent: str
    kind: str
    run: _Run
    here: str | None = None
    travel: float = 0.0  # seconds driven to the current task

    def process(self) -> Generator[simpy.Event, Any, None]:
        run, s = self.run, self.run.session
        while True:
            if s.finished() or run.env.now > run.horizon:
                run.alive -= 1
                run.notify(keep_waiting=True)
                return
            task = self._next_task()
            ahead = self._walk_ahead() if task is None else 0.0
            if ahead > 0:  # go to where the next task starts and wait there, as people and robots do
                yield run.env.timeout(ahead)
                continue
            if task is None:
                run.waiting += 1
                if run.waiting >= run.alive and not s.running and not s.processes:
                    run.alive -= 1
                    run.waiting -= 1
                    run.notify(keep_waiting=True)
                    return  # nobody can move any more: the trial is over
                yield run.changed
                continue
            if self._declines(task):
                continue
            yield from self._approach(task)
            if self._next_task() != task:
                continue  # the plan changed while driving (another task is next), or someone took the knife
            yield from self._perform(task)

    def _next_task(self) -> str | None:
        """The agent's next planned task, if it may begin (event-triggered: predecessors done)."""
        s = self.run.session
        queue = s.remaining_for(self.agent)
        task = queue[0] if queue else None
        if task is None or (s.config.execution == "event" and not s.preds_done(task)):
            return None
        return None if self.run.truth.holder(task, s) is not None else task

    def _walk_ahead(self) -> float:
        """Seconds to walk to the next task's start while it cannot begin yet (0: stay)."""
        run, s = self.run, self.run.session
        queue = s.remaining_for(self.agent)
        task = queue[0] if queue else None
        if task is None or not run.truth.knows(task) or s.paused_until.get(self.agent, 0.0) > run.env.now:
            return 0.0
        start = run.truth.problem.task(task).start_location
        if start is None or start == self.here:
            return 0.0
        seconds = run.truth.travel(self.agent, self.here, task)
        self.here = start
        s.depart(self.agent, task, run.env.now, seconds)
        return seconds

    def _declines(self, task: str) -> bool:
        """Decline mode: the person says "not me" (and answers the question it may raise)."""
        run, s = self.run, self.run.session
        model = run.models.get(self.agent)
        if model is None or not model.declines(task, SubTask.parse(task).verb):
            return False
        s.decline(self.agent, task, run.env.now)
        drop = model.params.decline_answer == "drop"
        for q in [q for q in s.questions.values() if q.agent == self.agent]:
            s.answer(q.task, drop=drop, t=run.env.now)
        run.sync_truth()
        run.notify()
        return True

    def _approach(self, task: str) -> Generator[simpy.Event, Any, None]:
        """Wait for the planned time (time-triggered), the end of a pause, then drive there."""
        run, s, env = self.run, self.run.session, self.run.env
        if s.config.execution == "time":
            planned = s.planned_start(task) or env.now
            wait = planned - env.now - run.truth.travel(self.agent, self.here, task)
            if wait > 1e-9:
                yield env.timeout(wait)
        until = s.paused_until.get(self.agent)
        if until is not None and until > env.now:
            yield env.timeout(until - env.now)
        self.travel = run.truth.travel(self.agent, self.here, task)
        if self.travel > 0:
            s.depart(self.agent, task, env.now, self.travel)
            yield env.timeout(self.travel)
            if run.truth.knows(task):
                self.here = run.truth.problem.task(task).start_location or self.here

    def _perform(self, task: str) -> Generator[simpy.Event, Any, None]:
        """Start `task` on the truth, do it (with the person's draw and pause), finish, react."""
        run, s, env, agent = self.run, self.run.session, self.run.env, self.agent
        true_dur = run.truth.duration(task, agent)
        if true_dur is None:
            s.start(task, agent, env.now, self.travel)
            reason = run.truth.reasons.get((task, agent), "cannot do it")
            s.fail(task, agent, env.now, f"{task}: {agent} cannot do it ({reason})")
            run.notify()
            return
        if not s.start(task, agent, env.now, self.travel):
            run.notify()
            return
        if run.executor is not None and (self.kind == "robot" or run.executor_agents == "all"):
            failure = _execute(run.executor, s, agent, task, true_dur)
            if failure is not None:
                yield env.timeout(failure.seconds)
                s.execution_failed(task, agent, env.now, failure.reason)
                run.notify()
                return
        here, self.here = self.here, run.truth.end_location(task, self.here)
        unattended = run.truth.unattended(task)  # a process that runs on its own after the start
        draw = TaskDraw(base_duration=true_dur - unattended)
        if self.kind == "human":
            draw = run.models[agent].next_task(true_dur - unattended, env.now)
            run.current[agent] = (draw, False)
        try:
            yield from self._work(draw)
        except simpy.Interrupt:  # a goal change called the task off: free where it began
            run.current.pop(agent, None)
            self.here = here
            yield from self._sit_out_pause()
            return
        run.current.pop(agent, None)
        if unattended > 0:  # the agent leaves it running and is free; it ends by itself
            s.release(agent, env.now)
            env.process(self._process(task, unattended))
        else:
            s.finish(agent, env.now, paused=draw.pause_duration)
            self._ended(task)
        self._after(draw)

    def _ended(self, task: str) -> None:
        """The task is over: the executor that carried it out stops what it kept going (a stove)."""
        if self.run.executor is not None and (self.kind == "robot" or self.run.executor_agents == "all"):
            end_blocking(self.run.executor, self.agent, self.run.session.graph.get(task))

    def _process(self, task: str, seconds: float) -> Generator[simpy.Event, Any, None]:
        """An unattended process (a pot boiling) runs its course and ends the task."""
        yield self.run.env.timeout(seconds)
        self.run.session.finish_process(task, self.run.env.now)
        self._ended(task)
        self.run.notify()

    def _work(self, draw: TaskDraw) -> Generator[simpy.Event, Any, None]:
        """The task's true time, with the person's pause inside it (xi2) if the draw has one."""
        run, s, env = self.run, self.run.session, self.run.env
        if draw.pause_offset is None:
            yield env.timeout(draw.base_duration)
            return
        yield env.timeout(draw.pause_offset)
        run.current[self.agent] = (draw, True)
        s.pause(self.agent, env.now, draw.pause_duration)
        run.notify()
        yield env.timeout(draw.pause_duration)
        s.resume(self.agent, env.now)
        yield env.timeout(draw.base_duration - draw.pause_offset)

    def _sit_out_pause(self) -> Generator[simpy.Event, Any, None]:
        """A person whose task is called off during their pause is still away until it ends."""
        s, env = self.run.session, self.run.env
        until = s.paused_until.get(self.agent, 0.0)
        if until > env.now:
            yield env.timeout(until - env.now)
            s.resume(self.agent, env.now)

    def _after(self, draw: TaskDraw) -> None:
        """xi1 reports when a robot finishes, step-wise re-plans, the person's goal change."""
        run, s, now = self.run, self.run.session, self.run.env.now
        if self.kind == "robot":
            for h, (hdraw, paused) in sorted(run.current.items()):
                if h in s.running:  # xi1: the human says how long their task takes in all
                    # (a pot they are putting on the burner: its cooking included)
                    process = run.truth.unattended(s.running[h].task)
                    s.report_progress(
                        h, now, hdraw.base_duration + (hdraw.pause_duration if paused else 0) + process
                    )
        if run.method.step_replan and not s.finished():
            s.step_replan(now)
        if draw.goal_change_after and not run.method.knows_future:
            before = len(s.called_off)
            s.utterance(goal_change_for(s.graph.goal), now)
            for ex in s.called_off[before:]:
                run.procs[ex.agent].interrupt("called off")
            run.sync_truth()
        run.notify()


def _execute(
    executor: RobotExecutor, session: Session, agent: str, task: str, seconds: float
) -> ExecutionResult | None:
    """Run a robot task on the executor; the failed ExecutionResult, or None when it completed."""
    locations = ground_graph(session.graph, session.scene, session.estimate.work_area)[task]
    result = run_blocking(executor, agent, session.graph.get(task), locations, seconds)
    return None if result.ok else result


def pause_draws(setup: _Setup) -> dict[str, tuple[int, float]]:
    """Per human: (which of their tasks, 0-based, holds the pause, its seconds), from the same draws.

    Algorithm 1's pause draws do not depend on the durations, so a copy of each person's
    stream tells in advance what the trial will realise: what an oracle knows.
    """
    out = {}
    models = _human_models(setup.team, setup.seed, setup.mode, setup.human, setup.human_model)
    for person, model in models.items():
        for index in range(100):
            draw = model.next_task(1.0, 0.0)
            if draw.pause_offset is not None:
                out[person] = (index, draw.pause_duration)
                break
    return out


def oracle_trial(
    graph: TaskGraph, scene: Scene, config: SessionConfig, method: Method, setup: _Setup
) -> Trial:
    """The best realised trial over full-knowledge plans: a lower reference no method should beat.

    Without pauses it plans once on the truth (the final goal included) and that plan is
    what the trial realises. A pause falls in a person's k-th task, so which task holds it
    depends on the plan: the known-pauses model (heron.schedule.known_pauses) chooses it
    knowingly and the plan runs without re-planning. Unless that plan is proven optimal,
    the truth re-planned when the pause comes is tried too, and the known-pauses model
    again from the better realised run of the two.
    """
    from heron.schedule.known_pauses import PROVEN

    pauses = pause_draws(setup) if setup.mode == "pause" else {}
    if not pauses:
        return _trial(graph, scene, config, method, setup)
    known = [[person, k, seconds] for person, (k, seconds) in sorted(pauses.items())]
    # one solve a trial, no re-plans: twice the session's budget proves most plans optimal
    static = config.replace(replan_on=(), solver="cpsat", time_limit=ORACLE_BUDGET * config.time_limit)

    def planned(start_from: list[list[Any]]) -> Trial:
        options = {"pauses": known, "start_from": start_from}
        return _trial(graph, scene, static.replace(solver_options=options), method, setup)

    best = planned([])
    if (best.session.replans[0].schedule.reason or "").startswith(PROVEN):
        return best
    replanned = _trial(graph, scene, config, method, setup)
    if _better(replanned, best):
        best = replanned
    again = planned([[e.task, e.agent, e.start] for e in best.session.done.values()])
    return again if _better(again, best) else best


#: The known-pauses plan's budget, in multiples of the session's time limit (baking's
#: 18-task plans with a pause are proven optimal at 1.0-1.6 deterministic seconds).
ORACLE_BUDGET = 2.0


def _better(a: Trial, b: Trial) -> bool:
    ra, rb = a.results(), b.results()
    return (ra["success"], -ra["final_makespan"]) > (rb["success"], -rb["final_makespan"])
