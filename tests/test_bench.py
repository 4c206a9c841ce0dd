"""The benchmark runner: metrics by hand, identical numbers across backends, resume, LLM cache."""

import math
import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest

from heron.experiment import Store, grid, run_grid
from heron.metrics import summarize
from heron.report import table1
from tests.conftest import ROOT
from tests.fake_llm import FakeLLM, recorded

SMALL = dict(tasks=["salad"], methods=["heron", "heron-wo-milp"], trials=2, seed=7, time_limit=0.3)


def _r(success, tr, balance, steps, span, checklist=None):
    return {
        "success": success,
        "transport_rate": tr,
        "balance": balance,
        "total_steps": steps,
        "final_makespan": span,
        "checklist_complete": success if checklist is None else checklist,
    }


def test_metrics_by_hand():
    s = summarize(
        [
            _r(True, 1.0, 0.5, 10, 100.0),
            _r(False, 0.5, 0.0, 4, 300.0, checklist=True),
            _r(True, 1.0, 1.0, 12, 80.0),
        ]
    )
    assert s["SR"] == pytest.approx(2 / 3) and s["SR_checklist"] == 1.0
    assert s["TR"] == pytest.approx(2.5 / 3) and s["B"] == pytest.approx(0.5)
    assert s["TS"] == pytest.approx(26 / 3)
    assert s["TI"] == pytest.approx(90.0)  # successful trials only
    assert summarize([_r(False, 0.2, 0.0, 1, 50.0)])["TI"] is None


def test_paired_wins_and_interval_by_hand():
    from heron.metrics import mape, oracle_beaten, paired

    ours = [
        _r(True, 1, 1, 1, 10.0),
        _r(True, 1, 1, 1, 12.0),
        _r(True, 1, 1, 1, 20.0),
        _r(False, 1, 1, 1, 5.0),
    ]
    theirs = [
        _r(True, 1, 1, 1, 11.0),
        _r(True, 1, 1, 1, 15.0),
        _r(False, 1, 1, 1, 9.0),
        _r(True, 1, 1, 1, 6.0),
    ]
    p = paired(ours, theirs)
    # wins: faster twice, succeeded where they failed once; both succeed twice, diffs -1 and -3.
    assert (p["wins"], p["n"], p["both"]) == (3, 4, 2)
    assert (p["ties"], p["losses"]) == (0, 1)  # the last: they succeed where we fail
    assert p["diff"] == pytest.approx(-2.0)
    half = 12.7062 * math.sqrt(2) / math.sqrt(2)  # t(0.975, 1) x sd / sqrt(n), sd of (-1, -3) = sqrt(2)
    assert p["lo"] == pytest.approx(-2.0 - half, abs=1e-3) and p["hi"] == pytest.approx(-2.0 + half, abs=1e-3)
    assert oracle_beaten(ours, theirs) == [0, 1, 2]
    rec = {"estimates": [("h", 1, 8.0, 8.0, 10.0), ("h", 2, 5.0, 6.0, 5.0), ("h", 3, 4.0, 9.0, 10.0)]}
    assert mape([rec], after=0) == pytest.approx((0.2 + 0.0 + 0.6) / 3)
    assert mape([rec], after=2) == pytest.approx(0.1)  # only the third task, at its start estimate


def test_below_by_the_means_and_paired():
    """A baseline that succeeds only in short trials has the lower mean TI though it is slower on
    every trial both succeed in: `below` says so in its two forms."""
    from heron.metrics import below, paired

    ours = [_r(True, 1, 1, 1, ti) for ti in (70.0, 72.0, 110.0, 112.0)]
    theirs = [_r(ok, 1, 1, 1, ti) for ok, ti in ((True, 80.0), (True, 82.0), (False, 90.0), (False, 95.0))]
    # means: ours (70 + 72 + 110 + 112) / 4 = 91 against theirs (80 + 82) / 2 = 81; paired: -10 and -10.
    assert below(ours, theirs) == (False, True)
    assert below(theirs, ours) == (True, False)  # its SR (0.5) is below ours (1.0)
    failing = [_r(False, 1, 1, 1, 50.0)] * 4
    assert below(ours, failing) == (True, True) and below(failing, ours) == (False, False)
    same = paired(ours, [_r(True, 1, 1, 1, 70.0), *ours[1:3], failing[0]])
    assert (same["wins"], same["ties"], same["losses"]) == (1, 3, 0)


def test_trials_both_methods_failed_are_left_out_of_the_paired_counts():
    """Both failed twice (left out), we fail where they succeed (a loss), 10 against 11 (a
    win, -1 s), 12 against 12 (a tie, 0 s): 1 / 1 / 1 of 3, difference -0.5 s over 2 trials."""
    from heron.metrics import paired
    from heron.report import grid_table
    from heron.report import paired as paired_table

    ours = [_r(False, 0, 0, 1, 50.0), _r(False, 0, 0, 1, 9.0), _r(True, 1, 1, 1, 10.0)]
    ours += [_r(True, 1, 1, 1, 12.0), _r(False, 0, 0, 1, 60.0)]
    theirs = [_r(False, 0, 0, 1, 40.0), _r(True, 1, 1, 1, 9.0), _r(True, 1, 1, 1, 11.0)]
    theirs += [_r(True, 1, 1, 1, 12.0), _r(False, 0, 0, 1, 70.0)]
    p = paired(ours, theirs)
    assert (p["wins"], p["ties"], p["losses"], p["n"], p["excluded"]) == (1, 1, 1, 3, 2)
    assert p["both"] == 2 and p["diff"] == pytest.approx(-0.5)
    text = paired_table({("salad", "heron"): ours, ("salad", "llamar"): theirs}, ["salad"], ["llamar"])
    assert "| salad | llamar | 1/3 | 2 |" in text
    assert "not counted (neither wins, ties nor losses): 2." in text
    cells = {("salad", "1h1r", "paper", 0, "heron"): ours, ("salad", "1h1r", "paper", 0, "llamar"): theirs}
    grid = grid_table(cells, ["llamar", "heron"])
    assert "| 1 / 1 / 1 |" in grid and "wins against llamar 1 of 3 trials" in grid
    assert "not counted (neither wins, ties nor losses): 2." in grid


def test_the_team_table_pools_kitchens_and_keeps_trials_paired():
    """By (task, team): kitchen A, HERON 70 / 72 against 80 / 82 (two wins); kitchen B, 100 / 101
    against 100 / 99 (a tie, a loss). Pooled: 2 / 1 / 1, 50 % wins; means 85.75 and 90.25; the
    paired difference (-10 - 10 + 0 + 2) / 4 = -4.5; the oracle at 70 in every trial."""
    from heron.report import team_table

    def trials(*spans: float) -> list[dict]:
        return [_r(True, 1, 1, 1, ti) for ti in spans]

    cells = {
        ("salad", "2h1r", "A", 0, "heron"): trials(70.0, 72.0),
        ("salad", "2h1r", "A", 0, "llamar"): trials(80.0, 82.0),
        ("salad", "2h1r", "B", 0, "heron"): trials(100.0, 101.0),
        ("salad", "2h1r", "B", 0, "llamar"): trials(100.0, 99.0),
        **{("salad", "2h1r", k, 0, "oracle"): trials(70.0, 70.0) for k in "AB"},
    }
    text = team_table(cells, ["llamar", "heron", "oracle"])
    row = next(line for line in text.splitlines() if line.startswith("| salad | 2h1r |"))
    cols = [c.strip() for c in row.strip("|").split("|")]
    assert cols[2:5] == ["90.25", "85.75", "70.00"]
    assert cols[5:7] == ["2 / 1 / 1", "50.0 %"] and cols[7].startswith("-4.50 [")
    assert cols[8:10] == ["-", "-"]  # below llamar by the means and paired
    assert cols[10] == f"{(70 / 70 + 72 / 70 + 100 / 70 + 101 / 70) / 4:.4f}"
    assert "at least 75 % in 0 of 1 cells" in text


def test_a_cell_no_trial_can_succeed_in_is_said_with_its_reason():
    from heron.report import failed_cells

    fail = {**_r(False, 0, 0, 0, 0.0), "failures": ["task 'slice_Tomato': no agent can do it"]}
    cells = {
        ("salad", "0h1r", "paper", 0, "oracle"): [fail, fail],
        ("salad", "0h1r", "paper", 0, "heron"): [fail, fail],
        ("salad", "1h1r", "paper", 0, "oracle"): [fail, _r(True, 1, 1, 1, 90.0)],  # one success: fine
    }
    assert failed_cells(cells) == [
        "NO SUCCESS: oracle failed every trial of salad 0h1r paper warm=0: "
        "task 'slice_Tomato': no agent can do it"
    ]


def test_balance_and_steps_as_the_paper_counts_them():
    from heron.api import benchmark_scene, benchmark_task
    from heron.decompose.recipes import RecipeDecomposer
    from heron.session import SessionConfig
    from heron.simulate import simulate
    from heron.tasks import SubTask
    from heron.world import primitive_count

    scene = benchmark_scene("salad")
    graph = RecipeDecomposer().decompose(benchmark_task("salad")["goal"], scene)
    trial = simulate(graph, scene, seed=1, config=SessionConfig(time_limit=0.5))
    res, done = trial.results(), trial.session.done.values()
    humans = sum(e.agent == "human" for e in done)
    robots = sum(e.agent == "robot" for e in done)
    assert res["balance"] == pytest.approx(min(humans, robots) / max(humans, robots))
    assert res["total_steps"] == len(graph.tasks) == humans + robots
    assert res["primitive_steps"] == sum(primitive_count(SubTask.parse(e.task)) for e in done)
    busy = {k: sum(e.end - e.start for e in done if e.agent == k) for k in ("human", "robot")}
    assert res["balance_time"] == pytest.approx(min(busy.values()) / max(busy.values()))


def test_balance_of_an_idle_side_is_zero():
    from heron.agents import Team, default_human
    from heron.api import benchmark_scene, benchmark_task
    from heron.decompose.recipes import RecipeDecomposer
    from heron.simulate import simulate

    scene = benchmark_scene("salad")
    graph = RecipeDecomposer().decompose(benchmark_task("salad")["goal"], scene)
    trial = simulate(graph, scene, team=Team(agents=(default_human(),)), seed=1)
    assert trial.results()["balance"] == 0.0 and trial.results()["success"]


def _table(path, backend, **kw):
    store = Store(path)
    specs = grid(kw["tasks"], kw["methods"], kw["trials"], seed=kw["seed"], time_limit=kw["time_limit"])
    run_grid(specs, store, backend=backend, resume=True, workers=2)
    return table1(store.results(), kw["tasks"], kw["methods"], "")


def test_serial_and_process_backends_give_identical_tables(tmp_path):
    assert _table(tmp_path / "a.sqlite", "serial", **SMALL) == _table(
        tmp_path / "b.sqlite", "process", **SMALL
    )


def _grid_cells(path, backend):
    """A small generality grid (two teams, two kitchens) run on `backend`: its TI per cell and its table."""
    from heron.report import grid_table

    store = Store(path)
    teams, scenes = ["1h1r", "2h1r"], ["paper", "FloorPlan5"]
    specs = grid(["salad"], ["heron", "llamar"], 1, seed=3, time_limit=0.3, teams=teams, scenes=scenes)
    run_grid(specs, store, backend=backend, resume=True, workers=2)
    cells = store.cells()
    spans = {k: [r["final_makespan"] for r in v] for k, v in cells.items()}
    return spans, grid_table(cells, ["heron", "llamar"])


def test_ray_backend_runs_the_grid_as_serial_does(tmp_path):
    """`--backend ray` on a local Ray instance: every cell of a teams x kitchens grid, the same numbers."""
    pytest.importorskip("ray")
    serial, ray_run = _grid_cells(tmp_path / "a.sqlite", "serial"), _grid_cells(tmp_path / "r.sqlite", "ray")
    assert len(serial[0]) == 8 and serial == ray_run
    assert "| salad | 2h1r | FloorPlan5 |" in ray_run[1]


def test_seeds_pair_methods_and_do_not_depend_on_order():
    a = grid(["salad", "pasta"], ["heron", "llamar"], 3, seed=1)
    b = grid(["pasta", "salad"], ["llamar", "heron"], 3, seed=1)
    key = lambda s: (s.task, s.method, s.trial)  # noqa: E731
    assert sorted(a, key=key) == sorted(b, key=key)
    assert len({(s.seed, s.mode) for s in a if s.trial == 0}) == 1


def test_killed_bench_resumes_without_redoing_trials(tmp_path):
    out = tmp_path / "run"
    args = [
        sys.executable,
        "-m",
        "heron.cli",
        "bench",
        "--tasks",
        "salad",
        "--methods",
        "heron,llamar",
        "--trials",
        "8",
        "--backend",
        "serial",
        "--time-limit",
        "0.3",
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    db = out / "results.sqlite"
    deadline = time.time() + 120
    count = 0
    while time.time() < deadline and proc.poll() is None:
        if db.exists():
            with sqlite3.connect(db, timeout=30) as con:
                try:
                    count = con.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
                except sqlite3.OperationalError:
                    count = 0
            if count >= 2:
                break
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    with sqlite3.connect(db, timeout=30) as con:
        kept = {tuple(r) for r in con.execute("SELECT task, method, trial, result FROM trials")}
    assert 2 <= len(kept) < 16  # 8 trials x 2 methods: killed before the end, even on a loaded machine
    done = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    with sqlite3.connect(db, timeout=30) as con:
        after = {tuple(r) for r in con.execute("SELECT task, method, trial, result FROM trials")}
    assert kept <= after and len(after) == 16  # nothing finished was redone or lost
    fresh = tmp_path / "fresh"
    clean = subprocess.run([*args[:-1], str(fresh)], capture_output=True, text=True, timeout=300)
    assert clean.returncode == 0
    assert (out / "table1.md").read_text() == (fresh / "table1.md").read_text()


def test_rerun_without_resume_refuses_to_mix(tmp_path):
    from heron.errors import HeronError

    store = Store(tmp_path / "s.sqlite")
    specs = grid(["salad"], ["heron-wo-milp"], 1, time_limit=0.3)
    run_grid(specs, store, backend="serial")
    with pytest.raises(HeronError, match="--resume"):
        run_grid(specs, store, backend="serial")


def test_llm_answers_are_cached_in_the_store(tmp_path, monkeypatch):
    from heron.experiment import run_trial

    store = Store(tmp_path / "s.sqlite")
    spec = grid(["salad"], ["heron-wo-milp"], 1, llm="gpt-5", time_limit=0.3)[0]
    with FakeLLM([{"content": recorded("paper_decomposition_fp1.json")}]) as server:
        monkeypatch.setenv("HERON_LLM_BASE_URL", server.url)
        first = run_trial(spec, store.path)
        second = run_trial(spec, store.path)
    assert len(server.requests) == 1  # the second trial was answered from the cache
    assert first["success"] == second["success"]
    with sqlite3.connect(store.path) as con:
        assert con.execute("SELECT COUNT(*) FROM llm_cache").fetchone()[0] == 1


def test_heron_beats_the_step_wise_greedy_on_every_paper_task(tmp_path):
    """The Table 1 claim on a small grid: paired trials, HERON's mean TI below LLaMAR-like's."""
    tasks = ["salad", "baking", "chicken", "pasta"]
    store = Store(tmp_path / "t.sqlite")
    specs = grid(tasks, ["heron", "llamar"], 6, seed=3, time_limit=1.0)
    run_grid(specs, store, backend="process", resume=True, workers=2)
    results = store.results()
    for task in tasks:
        heron, llamar = results[task, "heron"], results[task, "llamar"]
        assert summarize(heron)["SR"] >= summarize(llamar)["SR"], task
        assert summarize(heron)["TI"] < summarize(llamar)["TI"], task


def _paper_trial(task, method, seed, mode, team="1h1r", scene="paper"):
    from dataclasses import replace

    from heron.baselines import get_method
    from heron.experiment import _graph, parse_team
    from heron.simulate import simulate

    graph, sc = _graph(task, scene, "", None)
    m = get_method(method)
    m = replace(m, config=m.config.replace(time_limit=0.5))
    return simulate(graph, sc, parse_team(team), seed=seed, mode=mode, method=m)


def test_smart_llm_waits_for_predecessors_and_a_slow_person_does_not_fail_it():
    from heron.agents import default_team
    from heron.human import HumanParams
    from heron.simulate import _human_models

    team = default_team()
    kappa = lambda s: _human_models(team, s, "none", HumanParams(), "paper")["human"].kappa  # noqa: E731
    seed = next(s for s in range(50) if kappa(s) > 1.1)
    trial = _paper_trial("salad", "smart-llm", seed, "none")
    res = trial.results()
    assert trial.kappa["human"] > 1.1 and res["violations"] == [] and res["success"]
    assert trial.session.replans[1:] == []  # static: it never re-plans


def test_ignoring_a_goal_change_fails_the_trial():
    trial = _paper_trial("salad", "smart-llm", 0, "goal_change")
    res = trial.results()
    assert res["goal_changed"] and not res["success"]
    assert "Apple" in " ".join(res["unmet_conditions"]) or res["transport_rate"] < 1.0
    heron = _paper_trial("salad", "heron", 0, "goal_change").results()
    assert heron["goal_changed"] and heron["success"]


def test_wo_pllm_keeps_the_common_sense_rules_but_no_physics(fp1):
    from heron.agents import default_team
    from heron.api import load_graph
    from heron.estimate.reference import CommonSenseEstimator

    graph = load_graph(ROOT / "examples" / "salad_graph.json")
    est = CommonSenseEstimator().estimate(graph, fp1, default_team())
    for task in est.problem.tasks:
        if task.id.startswith("slice"):
            assert set(task.duration) == {"human"}  # the knife rule
        else:
            assert task.duration == {"human": 10.0, "robot": 10.0}  # uniform, whatever the reach
    assert est.problem.travel == {}


def test_static_baselines_plan_a_dish_whose_microwave_runs_on_its_own():
    """A successor of an unattended process waits for its end even on the same agent (the
    list-scheduling of smart-llm and lip-llm used to start it when the agent was free)."""
    for name in ("lip-llm", "smart-llm"):
        trial = _paper_trial("baking", name, 0, "none")
        assert trial.session.replans[0].schedule.has_solution, name
        assert not any("invalid" in f for f in trial.results()["failures"]), name


def test_wo_pllm_knows_no_process_times_and_runs_a_dish_that_cooks():
    """Baking's microwave runs 60 s unattended in the physics model: the ablation's uniform
    10 s cannot hold that, so it plans the agent there for all of it (its trial used to crash)."""
    from heron.estimate.reference import CommonSenseEstimator
    from heron.experiment import _graph, parse_team

    graph, sc = _graph("baking", "paper", "", None)
    est = CommonSenseEstimator().estimate(graph, sc, parse_team("1h1r"))
    heat = est.problem.task("Heat_Mug_by_Microwave")
    assert heat.unattended == 0.0 and heat.duration == {"human": 10.0}
    result = _paper_trial("baking", "heron-wo-pllm", 0, "none").results()  # runs to its end
    assert result["total_steps"] > 0 and isinstance(result["success"], bool)


def test_task_suffix_scene_runs_in_that_kitchen():
    from heron.api import resolve_scene

    scene = resolve_scene("FloorPlan5:baking")
    assert scene.name.startswith("FloorPlan5") and scene.has_type("Flour") and scene.has_type("Sugar")
    assert resolve_scene("FloorPlan1:baking").has_type("Flour")


def test_bad_team_code_is_a_clear_error():
    from heron.errors import HeronError
    from heron.experiment import parse_team

    assert [a.id for a in parse_team("2h1r").agents] == ["human1", "human2", "robot"]
    with pytest.raises(HeronError, match="1h1r"):
        parse_team("2humans")


def test_oracle_is_never_beaten_and_knows_the_pause():
    from heron.agents import default_team
    from heron.human import HumanParams
    from heron.simulate import _Setup, pause_draws

    for seed in range(3):
        setup = _Setup(default_team(), seed, "pause", HumanParams(), "paper", None, "robots", {})
        pauses = pause_draws(setup)
        oracle = _paper_trial("salad", "oracle", seed, "pause").results()
        heron = _paper_trial("salad", "heron", seed, "pause").results()
        assert oracle["success"] and heron["final_makespan"] >= oracle["final_makespan"] - 1e-6, seed
        assert set(pauses) == {"human"} and 5.0 <= pauses["human"][1] <= 15.0


def test_the_oracle_places_two_peoples_pauses_knowingly():
    """2h2r salad trial 2 of the grid (seed 0): one person pauses in their first task, the
    other in their fourth. HERON re-planning at the pause realised 94.65 s, below the old
    oracle's 95.80 s; the known-pauses plan gives the other person at most three tasks."""
    from heron.experiment import run_trial

    specs = {s.method: s for s in grid(["salad"], ["heron", "oracle"], 3, teams=["2h2r"]) if s.trial == 2}
    assert specs["oracle"].mode == "pause"
    oracle, heron = run_trial(specs["oracle"]), run_trial(specs["heron"])
    assert oracle["success"] and heron["final_makespan"] >= oracle["final_makespan"] - 1e-6
    per_person = {}
    for e in oracle["executed"]:
        per_person[e["agent"]] = per_person.get(e["agent"], 0) + 1
    assert per_person.get("human1", 0) <= 3  # its pause would come in its 4th task


def test_heron_does_not_beat_the_oracle_where_it_once_did():
    """Chicken trials 6 and 11 of the default grid (pause in the person's first task):
    HERON's realised time is not below the oracle's."""
    from heron.experiment import run_trial

    specs = {(s.method, s.trial): s for s in grid(["chicken"], ["heron", "oracle"], 12) if s.trial in (6, 11)}
    for i in (6, 11):
        assert specs["oracle", i].mode == "pause"
        oracle, heron = run_trial(specs["oracle", i]), run_trial(specs["heron", i])
        assert oracle["success"] and heron["final_makespan"] >= oracle["final_makespan"] - 1e-6, i


def test_every_agent_of_a_bigger_team_is_learned():
    trial = _paper_trial("salad", "heron", 2, "none", team="2h2r")
    counts = trial.session.learner.counts()
    workers = {e.agent for e in trial.session.done.values()}
    assert {f"agent/{a}" for a in workers} <= set(counts) and len(workers) >= 3


def test_warm_grid_trains_once_and_every_method_starts_from_it(tmp_path):
    store = Store(tmp_path / "w.sqlite")
    specs = grid(["salad"], ["heron", "smart-llm"], 1, seed=4, time_limit=0.3, warm=2)
    run_grid(specs, store, backend="serial")
    priors = store.priors("1h1r", "paper", 2)
    assert priors and any(name.startswith("verb/robot/") for name in priors)
    cells = store.cells()
    assert set(cells) == {("salad", "1h1r", "paper", 2, "heron"), ("salad", "1h1r", "paper", 2, "smart-llm")}


def test_calibration_cli_show_and_reset(tmp_path, run_cli):
    db = tmp_path / "cal.sqlite"
    code, _, err = run_cli("simulate", "make a salad", "--seed", "1", "--time-limit", "0.5", "--store", db)
    assert code == 0, err
    code, shown, _ = run_cli("calibration", "show", "--store", db)
    assert code == 0 and "put_in" in shown and "robot" in shown
    from heron.learning import SLOPE, CalibrationStore

    slope = next(r[3] for r in CalibrationStore(db).rows() if r[:2] == ("robot", SLOPE))
    assert f"s = {slope:+.3f}" in shown  # a slope is shown as itself, not as exp(slope) like a factor
    assert "Verb '*': the agent's own factor" in " ".join(shown.split())  # every marker row explained
    assert "'**': the kind's factor" in " ".join(shown.split())
    code, said, _ = run_cli("calibration", "reset", "--store", db)
    assert code == 0 and "rows removed" in said
    assert "put_in" not in run_cli("calibration", "show", "--store", db)[1]


def test_a_report_during_a_pot_on_the_burner_includes_its_cooking():
    """Pasta trial 15 of the default grid (goal change): the person reports on the heat
    while still at the burner; the report gave the 2 s at the stove without the 120 s of
    boiling, so the oracle (and HERON) re-planned as if the pasta were done at once, and
    HERON beat the oracle (163.73 s < 165.17 s). Knowing everything, the oracle now never
    re-plans, and nothing beats it."""
    from heron.experiment import run_trial

    specs = {s.method: s for s in grid(["pasta"], ["heron", "oracle"], 16) if s.trial == 15}
    assert specs["oracle"].mode == "goal_change"
    oracle, heron = run_trial(specs["oracle"]), run_trial(specs["heron"])
    assert oracle["success"] and oracle["replanning_count"] == 0
    assert heron["final_makespan"] >= oracle["final_makespan"] - 1e-6


def test_a_beaten_oracle_is_a_bug_unless_its_plan_was_cut_by_the_wall_clock_guard():
    """Under heavy load CP-SAT can miss its deterministic limit and the hang guard cuts the
    oracle's solve (a 15 s wall solve gave 777.86 s where 726.58 s is its plan): the
    report says so instead of calling HERON's faster run a bug, and counts such trials."""
    from heron.report import oracle_bugs

    def run(seconds: float, cut: int = 0) -> dict:
        return {"success": True, "final_makespan": seconds, "cut_by_guard": cut}

    cells = {
        ("chicken", "1h2r", "FloorPlan24", 0, "heron"): [run(737.16), run(737.71), run(740.0)],
        ("chicken", "1h2r", "FloorPlan24", 0, "oracle"): [run(777.86, cut=1), run(740.0), run(726.58)],
    }
    lines = oracle_bugs(cells, ["heron", "oracle"])
    where = "heron beat the oracle on chicken 1h2r FloorPlan24 warm=0 trial"
    assert lines[0].startswith(f"NOT CHECKED: {where} 0: 737.16 s < 777.86 s, but the oracle's plan was cut")
    assert lines[0].endswith("rerun with fewer --workers")
    assert lines[1] == f"BUG: {where} 1: 737.71 s < 740.00 s"
    guard = "Trials with a solve cut by the wall-clock guard (may differ from run to run)"
    assert lines[2] == f"{guard}: oracle 1"
    assert len(lines) == 3


def test_a_difference_from_one_trial_has_no_interval():
    """One paired trial has no spread: the table says so instead of printing [-inf, +inf]."""
    from heron.metrics import paired
    from heron.report import _diff

    assert (
        _diff(paired([_r(True, 1, 1, 1, 70.0)], [_r(True, 1, 1, 1, 80.0)]))
        == "-10.00 [one trial: no interval]"
    )


def test_plots_of_trials_that_all_failed_leak_no_warning(tmp_path):
    """Every trial failed (TI of none): the TI chart says so instead of a log axis of
    zeros, which was matplotlib's 'no positive values' UserWarning on the user's console."""
    import warnings

    from heron.report import plots

    fail = _r(False, 0, 0, 0, 0.0)
    results = {("salad", m): [fail, fail] for m in ("heron", "llamar")}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        written = plots(results, ["salad"], ["heron", "llamar"], tmp_path)
    assert [p.name for p in written] == ["sr_ti.png"]  # no HERON trial succeeded: no Gantt
    assert written[0].stat().st_size > 5_000
