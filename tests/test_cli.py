import json

import pytest

from heron.cli import schedule_lines
from heron.problem import Schedule, load_problem, schedule_violations
from heron.schedule import solver_names
from tests.conftest import EXAMPLES


def test_solve_salad_problem_json_is_optimal_at_the_hand_worked_value(run_cli):
    code, out, err = run_cli("solve", EXAMPLES / "salad_problem.json", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] == "OPTIMAL"
    assert data["makespan"] == pytest.approx(87.6)  # 6.4 + 3 x 25 + 6.2, see tests/scenarios.py
    assert set(data) >= {"status", "makespan", "lower_bound", "solve_seconds", "solver", "entries"}
    schedule = Schedule.model_validate(data)
    assert schedule_violations(load_problem(EXAMPLES / "salad_problem.json"), schedule) == []


@pytest.mark.parametrize("solver", ["cpsat", "greedy", "fifo"])
def test_solve_table_lines_follow_the_paper_layout(run_cli, solver):
    code, out, _ = run_cli("solve", EXAMPLES / "salad_problem.json", "--solver", solver)
    assert code == 0
    rows = [line for line in out.splitlines() if line.startswith("- ")]
    assert len(rows) == 11
    assert all(" | " in r and " → " in r for r in rows)
    assert "Makespan:" in out


def test_plan_from_graph_prints_a_valid_schedule_and_gantt(run_cli, tmp_path):
    png = tmp_path / "g.png"
    code, out, err = run_cli(
        "plan", "--graph", EXAMPLES / "salad_graph.json", "--scene", "FloorPlan1", "--json", "--gantt", png
    )
    # the paper's graph was written for a knife on the counter; FloorPlan1 keeps it in a closed drawer
    assert code == 3, err
    data = json.loads(out)
    assert len(data["tasks"]) == 11 and data["dependencies"]
    assert data["runs_as_given"] is False and len(data["problems"]) == 1
    assert "pickup_Knife: the Knife is inside the closed Drawer" in data["problems"][0]
    from heron.api import plan_graph

    plan = plan_graph(EXAMPLES / "salad_graph.json", "FloorPlan1")
    assert data["schedule"]["makespan"] == pytest.approx(plan.schedule.makespan)
    assert schedule_violations(plan.problem, Schedule.model_validate(data["schedule"])) == []
    slices = [e for e in data["schedule"]["entries"] if e["task"].startswith("slice_")]
    assert {e["agent"] for e in slices} == {"human"}
    assert png.stat().st_size > 10_000


def test_a_graph_that_cannot_run_as_scheduled_is_said_so(run_cli, tmp_path):
    """The salad graph without its dependencies: its schedule puts the tomato in the bowl before
    anyone fetched it; each step that cannot run there is named (the paper's graph, written
    for a knife on the counter, also learns that FloorPlan1 keeps it in a closed drawer)."""
    graph = json.loads((EXAMPLES / "salad_graph.json").read_text())
    loose = _write(tmp_path, "loose.json", json.dumps({"tasks": graph["tasks"], "dependencies": []}))
    code, out, err = run_cli("plan", "--graph", loose, "--scene", "FloorPlan1")
    assert code == 3 and "Makespan" in out
    assert "put_Tomato_in_Bowl: the Tomato has not been fetched yet" in out
    assert "pickup_Knife: the Knife is inside the closed Drawer; open it first" in out
    code, out, err = run_cli("plan", "make a salad", "--scene", "FloorPlan1")
    assert code == 0 and "as scheduled" not in err + out  # HERON's own graphs run as scheduled
    assert "WARNING" not in out


def test_a_plan_that_cannot_run_is_no_clean_success(run_cli, tmp_path):
    """A slice before the knife is fetched (and the tomato never fetched): the schedule is
    printed, but below a WARNING naming both steps, and the exit code is 3; the JSON says
    so too, and carries the explanation when --explain is asked for."""
    graph = {"tasks": ["slice_Tomato", "pickup_Knife"], "dependencies": [["slice_Tomato", "pickup_Knife"]]}
    path = _write(tmp_path, "g.json", json.dumps(graph))
    code, out, err = run_cli("plan", "--graph", path)
    assert code == 3, err
    lines = out.splitlines()
    assert lines[0].startswith("WARNING: this plan cannot run as given (2 step(s) would fail; exit code 3)")
    assert "slice_Tomato: the Tomato has not been fetched" in lines[1]
    assert "pickup_Knife: the Knife is inside the closed Drawer" in lines[2]
    assert any(line.startswith("--- Optimal Schedule") for line in lines[3:])
    code, out, err = run_cli("plan", "--graph", path, "--json", "--explain")
    assert code == 3, err
    data = json.loads(out)
    assert data["runs_as_given"] is False and len(data["problems"]) == 2 and data["notes"] == []
    rows = {(r["task"], r["agent"]): r for r in data["explanation"]["rows"]}
    assert set(rows) == {(t, a) for t in graph["tasks"] for a in ("human", "robot")}
    robot_slices = rows["slice_Tomato", "robot"]
    assert robot_slices["capable"] is False and "knife work" in robot_slices["reason"]
    assert data["explanation"]["work_area"]


def test_a_team_that_cannot_do_the_goal_fails_alike_in_plan_and_simulate(run_cli, tmp_path):
    """A robot alone cannot slice (the knife rule of capability_rules.yaml): `plan` and
    `simulate` both exit 1 with the same reason, naming the rule and the fix."""
    team = _write(tmp_path, "robot.json", json.dumps({"agents": [{"id": "r1", "kind": "robot"}]}))
    why = (
        "task 'slice_Tomato': no agent of the team can do it (r1: rule: knife work needs human "
        "dexterity and is unsafe for the robot (sharp tool)); add a human to the team file "
        "(heron/data/capability_rules.yaml allows it)"
    )
    code, out, err = run_cli("plan", "make a salad", "--agents", team)
    assert code == 1 and f"[Optimizer] No schedule (Status: INFEASIBLE): {why}" in out, out + err
    code, out, err = run_cli("simulate", "make a salad", "--agents", team, "--json")
    assert code == 1 and f"[Optimizer] No schedule (Status: INFEASIBLE): {why}" in err, out + err
    assert json.loads(out)["success"] is False


def test_bench_refuses_a_team_that_cannot_do_a_task(run_cli, tmp_path):
    """0h1r cannot slice the salad's tomato: refused before any trial (nothing written)."""
    code, out, err = run_cli("bench", "--teams", "0h1r", "--trials", "1", "--out", tmp_path / "b")
    assert code == 2
    assert (
        "team 0h1r cannot do salad in its paper kitchen: task 'slice_Tomato': no agent of the team "
        "can do it (robot: rule: knife work" in err + out
    )
    assert "drop 0h1r from --teams, or salad from --tasks" in err + out
    assert not (tmp_path / "b").exists()


def test_plan_json_carries_the_notes(run_cli):
    """'3 salads' is planned as one: the note that says so is in the JSON, not only on stderr."""
    code, out, err = run_cli("plan", "make 3 salads", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["notes"] == ["you asked for 3 of salad; HERON plans one (one of each dish)"]
    assert data["runs_as_given"] is True and data["problems"] == [] and "explanation" not in data


def test_a_step_the_kitchen_cannot_do_is_said_so(run_cli, tmp_path):
    """AI2-THOR cannot switch a Fridge on: a note names the step (whatever the order of the
    steps), and the schedule is still printed; the slice before its pickup ends gets one too."""
    graph = {"tasks": ["pickup_Apple", "slice_Apple", "toggle_on_Fridge"], "dependencies": []}
    code, out, err = run_cli("plan", "--graph", _write(tmp_path, "g.json", json.dumps(graph)))
    assert code == 3 and "Makespan" in out and "toggle_on_Fridge |" in out
    notes = [line for line in out.splitlines() if line.startswith("  ! ")]
    assert len(notes) == 2, err
    assert any("toggle_on_Fridge: a Fridge cannot be switched on or off" in n for n in notes)
    assert any("remove or replace the step" in n for n in notes)
    assert any("slice_Apple: the Apple has not been fetched" in n for n in notes)


def test_a_replay_that_differs_names_what_differs(run_cli, tmp_path):
    log = tmp_path / "run.jsonl"
    code, _, err = run_cli("simulate", "make a salad", "--seed", "2", "--log", log)
    assert code == 0, err
    code, _, err = run_cli("replay", log)
    assert code == 0 and "replay matches the log" in err
    lines = log.read_text().splitlines()
    final = json.loads(lines[-1])
    assert final["type"] == "final"
    log.write_text("\n".join([*lines[:-1], json.dumps({**final, "final_makespan": 1.5})]) + "\n")
    code, _, err = run_cli("replay", log)
    assert code == 1
    assert "replay DIFFERS from the log in final_makespan (e.g. final_makespan: replayed" in err
    assert "logged 1.5)" in err


def test_a_replay_checks_every_line_not_only_the_results(run_cli, tmp_path):
    """A re-plan line removed, or its makespan edited, leaves the final results as they were:
    the replay still finds it, and names the line."""
    log = tmp_path / "run.jsonl"
    assert run_cli("simulate", "make a salad", "--seed", "2", "--mode", "pause", "--log", log)[0] == 0
    lines = log.read_text().splitlines()
    n = next(i for i, line in enumerate(lines) if json.loads(line)["type"] == "replan" and i > 1)
    edited = {**json.loads(lines[n]), "makespan": 50.0}
    for changed in ([*lines[:n], *lines[n + 1 :]], [*lines[:n], json.dumps(edited), *lines[n + 1 :]]):
        log.write_text("\n".join(changed) + "\n")
        code, _, err = run_cli("replay", log)
        assert code == 1 and f"replay DIFFERS from the log at line {n + 1}: replayed" in err, err


def test_a_log_and_an_export_given_to_the_wrong_replay_say_which_command(run_cli, tmp_path):
    log, export = tmp_path / "run.jsonl", tmp_path / "thor.json"
    assert run_cli("simulate", "make a salad", "--seed", "1", "--log", log)[0] == 0
    assert run_cli("export", "make a salad", "--out", export)[0] == 0
    code, out, err = run_cli("replay", export)
    assert code == 2 and "AI2-THOR export, not an event log: play it with `heron replay-thor`" in err + out
    code, out, err = run_cli("replay-thor", log, "--controller", "fake")
    assert code == 2 and "event log, not an AI2-THOR export: re-run it with `heron replay`" in err + out


def test_plan_explain_gives_reasons(run_cli):
    code, out, _ = run_cli("plan", "--graph", EXAMPLES / "salad_graph.json", "--explain")
    assert code == 3  # FloorPlan1's knife is in a closed drawer (see above)
    assert "knife work" in out and "work area" in out


def test_every_printed_schedule_is_valid():
    from heron.api import plan_graph

    plan = plan_graph(EXAMPLES / "salad_graph.json", "FloorPlan1")  # plan_graph validates it
    lines = schedule_lines(plan.schedule)
    assert sum(1 for line in lines if line.startswith("- ")) == 11


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["plan", "--graph", EXAMPLES / "salad_graph.json", "--scene", "FloorPlan99"], "unknown scene"),
        (["plan", "--graph", 'GRAPH:{"tasks": ["open_Oven"]}'], "unknown object 'Oven'"),
        (["plan", "--graph", 'GRAPH:{"tasks": ["crack_Egg"]}'], "unknown verb 'crack'"),
        (
            [
                "plan",
                "--graph",
                'GRAPH:{"tasks": ["pickup_Egg", "slice_Egg"], "dependencies": '
                '[["pickup_Egg", "slice_Egg"], ["slice_Egg", "pickup_Egg"]]}',
            ],
            "cycle",
        ),
        (["plan", "--graph", 'GRAPH:{"tasks": ["pickup_Egg"], "deps": []}'], "unknown key 'deps'"),
        (["plan", "--graph", 'GRAPH:{"tasks": ["pickup_Egg"'], "malformed JSON"),
        (["solve", 'PROBLEM:{"agents": [{"id": "h", "kind": "human"}], "tasks": [], "x": 1}'], "unknown key"),
        (
            [
                "solve",
                'PROBLEM:{"agents": [{"id": "h", "kind": "human"}], "tasks": [{"id": "t", "duration": {}}]}',
            ],
            "no agent can do it",
        ),
        (["solve", "missing.json"], "file not found"),
        (["solve", EXAMPLES / "salad_graph.json"], "is a task graph (task names and dependencies)"),
        (
            [
                "solve",
                'PROBLEM:{"agents": [{"id": "h", "kind": "human"}], '
                '"tasks": [{"id": "t", "duration": {"h": -1}}]}',
            ],
            "tasks.0: task 't': duration for agent 'h' is negative",  # our words, no pydantic prefix
        ),
        (["solve", EXAMPLES / "salad_problem.json", "--solver", "gurobi"], "unknown solver 'gurobi'"),
    ],
)
def test_bad_input_is_one_clear_line_and_nonzero_exit(run_cli, tmp_path, args, fragment):
    real = []
    for a in args:
        a = str(a)
        if a.startswith(("GRAPH:", "PROBLEM:")):
            kind, text = a.split(":", 1)
            a = str(_write(tmp_path, f"{kind.lower()}.json", text))
        real.append(a)
    code, out, err = run_cli(*real)
    assert code != 0
    text = (err + out).strip()
    assert fragment in text
    assert "Traceback" not in text
    assert len(text.splitlines()) == 1, text


def test_resetting_a_profile_the_store_lacks_names_the_ones_it_has(run_cli, tmp_path):
    from heron.learning import CalibrationStore

    store = tmp_path / "cal.sqlite"
    code, _, err = run_cli("simulate", "make a salad", "--seed", "1", "--store", store)
    assert code == 0, err
    code, out, err = run_cli("calibration", "reset", "--store", store, "--profile", "nobody")
    assert code == 2 and "has no profile 'nobody'; its profiles: human, robot" in err + out
    assert {row[0] for row in CalibrationStore(store).rows()} == {"human", "robot"}  # nothing removed


def test_scenes_listing_and_show(run_cli):
    code, out, _ = run_cli("scenes")
    assert code == 0 and "FloorPlan30" in out
    code, out, _ = run_cli("scenes", "show", "FloorPlan1")
    assert code == 0
    assert "Knife|-01.70|+00.79|-00.22" in out and "pickupable" in out


def test_written_files_get_the_umask_mode_and_keep_a_replaced_files_mode(tmp_path):
    """Results are for colleagues too: a new file is 0666 less the umask (0644 under 022), as
    `open(path, "w")` makes it, not a temporary file's private 0600; a file it replaces keeps
    its mode; no temporary file is left behind."""
    import os

    from heron.io import write_atomic

    old = os.umask(0o022)
    try:
        fresh = write_atomic(tmp_path / "table.md", "x")
        private = tmp_path / "log.jsonl"
        private.write_text("old")
        private.chmod(0o600)
        write_atomic(private, "new")
    finally:
        os.umask(old)
    assert fresh.stat().st_mode & 0o777 == 0o644
    assert private.stat().st_mode & 0o777 == 0o600 and private.read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.jsonl", "table.md"]


FREE_AT = {
    "agents": [{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}],
    "tasks": [
        {"id": "heat", "duration": {"human": 10}, "unattended": 8},
        {"id": "stew", "duration": {"robot": 12}, "unattended": 8},
        {"id": "boil", "duration": {"human": 10}, "unattended": 8},
        {"id": "serve", "duration": {"human": 1}},
    ],
    "deps": [["heat", "serve"], ["stew", "serve"], ["boil", "serve"]],
    "now": 5,
    "running": [
        {"task": "heat", "agent": "human", "remaining": 1, "released": True},
        {"task": "stew", "agent": "robot", "remaining": 11},
    ],
}


@pytest.mark.parametrize("solver", solver_names())
def test_free_at_is_when_the_agent_is_free_of_the_task(run_cli, tmp_path, solver):
    # From now = 5: the human has left heat (1 s left) to run on its own, so is free of it
    # now, not at its end minus its 8 unattended seconds (-2); the robot's stew has 11 s
    # left, the last 8 on its own: free at 8; boil holds the human for its first 2 s.
    path = _write(tmp_path, "p.json", json.dumps(FREE_AT))
    code, out, err = run_cli("solve", path, "--solver", solver)
    assert code == 0, err
    rows = {r.split(" | ")[0][2:]: r for r in out.splitlines() if r.startswith("- ")}
    assert rows["heat"] == "- heat | human | 5.00 → 6.00  (free at 5.00s; it runs on its own)"
    assert rows["stew"] == "- stew | robot | 5.00 → 16.00  (free at 8.00s; it runs on its own)"
    start = float(rows["boil"].split(" | ")[2].split(" → ")[0])
    assert rows["boil"].endswith(f"(free at {start + 2:.2f}s; it runs on its own)")
    assert "free at" not in rows["serve"]


def test_a_contradictory_goal_exits_2_naming_both_phrases(run_cli):
    code, out, err = run_cli("plan", "make a salad with apple and without apple")
    assert code == 2 and not out
    assert err.strip() == (
        "error: 'with apple' and 'without apple' contradict each other: the salad cannot be both "
        "with and without the Apple; keep only one of the two"
    )
