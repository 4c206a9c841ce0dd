"""Unattended processes: a pot boiling holds the pot, not the person, in the schedule and
in the simulated trial."""

from __future__ import annotations

import json

import pytest

from heron import api
from heron.errors import ProblemError
from heron.problem import Entry, Problem, Schedule, load_problem, schedule_violations
from heron.schedule import solve, solver_names


def boil_and_slice(boils: int = 1) -> Problem:
    """One person: Boil (5 s attended + 600 s on its own, on the pot) and a 20 s Slice."""
    tasks = [
        {"id": f"Boil{i}", "duration": {"h": 605.0}, "unattended": 600.0, "resources": ["Pot"]}
        for i in range(1, boils + 1)
    ]
    return Problem.model_validate(
        {
            "agents": [{"id": "h", "kind": "human"}],
            "tasks": [*tasks, {"id": "Slice", "duration": {"h": 20.0}}],
        }
    )


def test_the_person_slices_while_the_pot_boils():
    s = solve(boil_and_slice(), solver="cpsat", time_limit=5.0)
    # by hand: Boil 0-605 (the person busy 0-5), Slice inside 5-605: makespan 605, not 625
    assert s.status == "OPTIMAL" and s.makespan == pytest.approx(605.0)
    boil, cut = s.entry("Boil1"), s.entry("Slice")
    assert boil.start + 5.0 <= cut.start + 1e-6 and cut.end <= boil.end + 1e-6
    assert s.lower_bound <= 605.0 + 1e-6


def test_the_pot_stays_busy_for_the_whole_process():
    s = solve(boil_and_slice(boils=2), solver="cpsat", time_limit=5.0)
    assert s.makespan == pytest.approx(1210.0)  # two boils one after the other on the one pot


@pytest.mark.parametrize("name", [n for n in solver_names() if n != "cpsat"])
def test_every_scheduler_gives_a_valid_schedule_never_better_than_the_optimum(name):
    s = solve(boil_and_slice(), solver=name, time_limit=5.0)  # solve() validates
    assert s.makespan >= 605.0 - 1e-6


def test_the_validator_still_holds_the_person_for_the_attended_part():
    p = boil_and_slice()
    early = Schedule(
        status="FEASIBLE",
        makespan=605.0,
        solver="hand",
        entries=(
            Entry(task="Boil1", agent="h", start=0, end=605),
            Entry(task="Slice", agent="h", start=3, end=23),
        ),
    )
    [why] = schedule_violations(p, early)
    assert "'Slice' starts at 3.000 s, before the previous task ends (5.000 s)" in why


def test_unattended_longer_than_the_task_is_refused(tmp_path):
    path = tmp_path / "p.json"
    bad = {
        "agents": [{"id": "h", "kind": "human"}],
        "tasks": [{"id": "B", "duration": {"h": 10}, "unattended": 700}],
    }
    path.write_text(json.dumps(bad))
    with pytest.raises(ProblemError, match=r"unattended 700\.0 s is longer than its 10\.0 s on 'h'"):
        load_problem(path)


def test_physics_marks_cooking_as_unattended():
    scene = api.benchmark_scene("pasta")
    problem = api.plan("make tomato pasta", scene).problem
    assert problem.task("Heat_Pot_by_StoveBurner").unattended == 120.0  # cooking_times.yaml
    assert problem.task("slice_Tomato").unattended == 0.0


def test_simulated_person_works_in_parallel_with_the_boiling_pot(tmp_path):
    log = tmp_path / "pasta.jsonl"
    trial = api.simulate("make tomato pasta", seed=1, mode="none", time_limit=1.0, log=log)
    s = trial.session
    assert s.results()["success"]
    heat = s.done["Heat_Pot_by_StoveBurner"]
    assert heat.agent == "human" and heat.released is not None
    assert heat.end - heat.released == pytest.approx(120.0, abs=1e-6)  # the process ran on its own
    processes = [e for e in s.done.values() if e.released is not None]
    inside = [
        (e.task, p.task)
        for e in s.done.values()
        for p in processes
        if e.agent == p.agent and e is not p and p.released <= e.start and e.end <= p.end
    ]
    assert inside  # the person did other work while a pot heated or boiled
    events = [json.loads(line) for line in log.read_text().splitlines()]
    assert any(e["type"] == "task_released" and e["task"] == "Heat_Pot_by_StoveBurner" for e in events)
    session, _, logged = api.replay(log)
    assert {"type": "final", **session.results()} == logged


def test_the_console_leaves_the_pot_on_and_ends_it_by_itself(tmp_path):
    """In the console "done" with a pot put on to heat means the person has left it: they
    are free at once, and the pot is done when its unattended time has run out."""
    import asyncio

    import networkx as nx

    from heron.server.live import LiveSession
    from heron.server.store import EventStore

    heat = "Heat_Pot_by_StoveBurner"

    async def run() -> tuple[LiveSession, list[dict], float, float]:
        store = EventStore(tmp_path / "c.db")
        live = LiveSession("s1", {"goal": "make tomato pasta", "scene": "FloorPlan1:pasta"}, 0.0, store)
        store.create(live.id, live.spec, live.created)
        clock = [0.0]
        live.clock = lambda: clock[0]  # type: ignore[method-assign]
        s = live.session
        deps = nx.DiGraph(s.graph.deps)
        before = nx.ancestors(deps, heat)
        for task in (t for t in nx.topological_sort(deps) if t in before):  # the person gets the pot on
            assert s.start(task, "human", clock[0]), task
            clock[0] += 10.0
            s.finish("human", clock[0])
        await live.apply({"type": "task_started", "task": heat})
        clock[0] += 2.0
        await live.apply({"type": "task_done"})
        released = clock[0]
        assert heat in s.processes and "human" not in s.running  # free while it heats
        assert live.state()["processes"][0]["task"] == heat
        unattended = s.problem.task(heat).unattended
        clock[0] = released + unattended - 1.0
        live.tick(clock[0])
        assert heat not in s.done
        clock[0] = released + unattended + 5.0
        live.tick(clock[0])
        return live, store.events(live.id), released, unattended

    live, events, released, unattended = asyncio.run(run())
    s = live.session
    assert s.done[heat].end == pytest.approx(released + unattended)
    assert s.processes == {}
    kinds = [(e["type"], e.get("task")) for e in events]
    assert ("task_released", heat) in kinds and ("task_done", heat) in kinds
    assert kinds.index(("task_released", heat)) < kinds.index(("task_done", heat))


def test_a_goal_change_while_the_pot_heats_on_its_own_keeps_the_heat():
    from heron.agents import Team, default_human, default_robot
    from heron.decompose.recipes import RecipeDecomposer
    from heron.human import goal_change_utterance
    from heron.session import Session, SessionConfig

    scene = api.benchmark_scene("chicken")
    graph = RecipeDecomposer().decompose(api.benchmark_task("chicken")["goal"], scene)
    team = Team(agents=(default_human("human"), default_robot("robot")))
    s = Session(scene=scene, team=team, graph=graph, config=SessionConfig(time_limit=1.0, replan_on=()))
    heat, t = "Heat_Pot_by_StoveBurner", 0.0
    for e in sorted(s.schedule.entries, key=lambda e: e.start):  # one step at a time up to the heat
        t += 1.0
        s.start(e.task, e.agent, t)
        if e.task == heat:
            s.release(e.agent, t + 1.0)
            break
        s.finish(e.agent, t + 0.5)
    assert list(s.processes) == [heat]
    # it was planned from a world where the pot was still in use: "the Pot is being used"
    s.utterance(goal_change_utterance(s.graph.goal.dish), t + 2.0)
    assert heat in s.graph.ids() and not [x for x in s.graph.ids() if x.startswith(heat + "_")]
    assert s.failures == [] and s.schedule.has_solution
    s.finish_process(heat, 1000.0)
    assert heat in s.done


def _pasta_up_to_the_boil(learner=None):
    """A pasta session run on plan up to the pot boiling on its own; (session, time)."""
    from heron.agents import Team, default_human, default_robot
    from heron.decompose.recipes import RecipeDecomposer
    from heron.session import Session, SessionConfig

    scene = api.benchmark_scene("pasta")
    graph = RecipeDecomposer().decompose(api.benchmark_task("pasta")["goal"], scene)
    team = Team(agents=(default_human("human"), default_robot("robot")))
    config = SessionConfig(time_limit=1.0)
    s = Session(scene=scene, team=team, graph=graph, config=config, learner=learner)
    heat, t = "Heat_Pot_by_StoveBurner", 0.0
    for e in sorted(s.schedule.entries, key=lambda e: e.start):  # on plan, one step at a time
        s.start(e.task, e.agent, t)
        if e.task == heat:
            s.release(e.agent, t + 1.0)
            break
        t += s.planned_duration(e.task, e.agent)
        s.finish(e.agent, t)
    assert list(s.processes) == [heat]
    return s, t


def test_a_process_ending_on_its_own_replans_what_waits_on_it():
    """When the pot has boiled, what is left is planned again if what was learned while it
    boiled moved a task still to start by more than epsilon (1 s): here the person's pickups
    taught the learner their speed, and their slice is now planned at 22.35 s, not 25."""
    s, t = _pasta_up_to_the_boil()
    entry = s.schedule.entry("slice_Tomato")
    assert abs(s.planned_duration("slice_Tomato", entry.agent) - (entry.end - entry.start)) > 1.0
    before = len(s.replans)
    s.finish_process("Heat_Pot_by_StoveBurner", t + 200.0)
    assert len(s.replans) == before + 1
    assert (s.replans[-1].trigger, s.replans[-1].time) == ("performance", pytest.approx(t + 200.0))
    assert all(e.start >= t + 200.0 - 1e-6 for e in s.schedule.entries if e.task not in s.done)


def test_a_process_ending_without_anything_learned_keeps_the_plan():
    """Nothing learned (the oracle's learner: every factor 1): the plan still holds, no re-plan."""
    from heron.learning import NullLearner

    s, t = _pasta_up_to_the_boil(NullLearner())
    before = len(s.replans)
    s.finish_process("Heat_Pot_by_StoveBurner", t + 200.0)
    assert len(s.replans) == before
