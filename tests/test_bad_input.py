"""The bad-input catalogue: every case exits 2 with one line on stderr naming the problem.

Each case runs `heron` in-process in an empty folder holding only its input files; after
the run the folder must hold exactly those files, unchanged (nothing left behind or
half-written), and neither stream may show a traceback.
"""

from __future__ import annotations

import copy
import json
import sqlite3
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest

from tests.conftest import EXAMPLES

PROBLEM = json.loads((EXAMPLES / "salad_problem.json").read_text())
GRAPH = json.loads((EXAMPLES / "salad_graph.json").read_text())
TEAM = {
    "agents": [
        {"id": "human", "kind": "human"},
        {"id": "robot", "kind": "robot", "arm": {"max_reach": 0.8}},
    ]
}
SCENE_OBJ = {"id": "CounterTop|+00.00|+00.90|-00.50", "type": "CounterTop", "position": {"x": 0, "z": -0.5}}
SCENE = {
    "scene": "Tiny",
    "agent_start": {"x": 0.0, "y": 0.9, "z": 0.0},
    "objects": [SCENE_OBJ],
    "reachable_positions": [{"x": 0.0, "z": 0.0}],
}


@dataclass
class Case:
    id: str
    args: list[str]
    expect: str
    files: dict[str, Any] = field(default_factory=dict)
    env: dict[str, str] = field(default_factory=dict)


def mutated(base: dict, path: tuple, value: Any) -> dict:
    """A deep copy of `base` with the item at `path` set to `value` (`...` deletes it)."""
    data = copy.deepcopy(base)
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is ...:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


def problem_case(name: str, path: tuple, value: Any, expect: str, env: dict | None = None) -> Case:
    return Case(
        f"problem-{name}", ["solve", "p.json"], expect, {"p.json": mutated(PROBLEM, path, value)}, env or {}
    )


NAN, INF = float("nan"), float("inf")

USAGE = [
    Case("bare-heron", [], "missing a command"),
    Case("unknown-command", ["nonsense"], "no such command"),
    Case("unknown-option", ["plan", "--bogus"], "no such option"),
    Case("solve-no-file", ["solve"], "missing argument"),
    Case("solve-extra-arg", ["solve", "a.json", "b.json"], "unexpected extra argument"),
    Case("scenes-show-no-name", ["scenes", "show"], "missing argument"),
    Case("scenes-unknown-sub", ["scenes", "nope"], "no such command"),
    Case("plan-neither", ["plan"], "give either a goal"),
    Case("plan-both", ["plan", "make a salad", "--graph", "g.json"], "give either a goal", {"g.json": GRAPH}),
    Case("plan-unknown-solver", ["plan", "--graph", "g.json", "--solver", "nope"], "nope", {"g.json": GRAPH}),
    Case("simulate-unknown-mode", ["simulate", "make a salad", "--mode", "nope"], "unknown mode"),
    Case("export-unknown-format", ["export", "make a salad", "--format", "nope"], "unknown export format"),
    Case("bench-backend", ["bench", "--backend", "nope"], "unknown --backend"),
    Case("bench-empty-tasks", ["bench", "--tasks", " , "], "--tasks is empty"),
    Case("bench-empty-methods", ["bench", "--methods", ""], "--methods is empty"),
    Case("bench-unknown-task", ["bench", "--tasks", "soup"], "soup"),
    Case("bench-unknown-method", ["bench", "--methods", "magic"], "magic"),
    Case("serve-public-no-token", ["serve", "--host", "0.0.0.0"], "heron_token"),
    Case("plan-empty-goal", ["plan", "  "], "goal is empty"),
    *[
        Case(
            f"work-area-{wa}",
            ["plan", "make a salad", "--work-area", wa],
            f"not a surface to gather things on: {why}",
        )
        for wa, why in (("Fridge", "it opens"), ("Floor", "it is the floor"), ("Bowl", "it is carried"))
    ],
    # An empty --work-area is a mistake, never "use the default": the flag is named, and the
    # kitchen's counter tops listed (FloorPlan1's first, by id).
    *[
        Case(
            f"{cmd}-work-area-{name}",
            [cmd, "make a salad", "--work-area", wa],
            f"the work area (--work-area) {wa!r} is empty; give a CounterTop id (scene FloorPlan1 has: "
            "CounterTop|+00.69|+00.95|-02.48, CounterTop|-00.08|+01.15|00.00",
        )
        for cmd in ("plan", "export")
        for name, wa in (("empty", ""), ("blank", "  \t"))
    ],
    Case("work-area-unknown", ["plan", "make a salad", "--work-area", "Bogus"],
         "'Bogus': unknown object 'Bogus' in scene FloorPlan1; give a CounterTop id (scene FloorPlan1 has: "
         "CounterTop|+00.69"),
    Case("plan-long-goal", ["plan", "make a salad " * 100], "longer than"),
    *[
        Case(f"time-limit-{v}", ["solve", "p.json", "--time-limit", v], "--time-limit", {"p.json": PROBLEM})
        for v in ("abc", "0", "-1", "nan", "inf", "-inf", "1e9", "")
    ],
    *[
        Case(f"time-limit-says-{v}", ["solve", "p.json", "--time-limit", v], why, {"p.json": PROBLEM})
        for v, why in (("nan", "nan is not a finite number"), ("1e9", "from 0.001 to 86400"))
    ],
    *[Case(f"trials-{v}", ["bench", "--trials", v], "--trials") for v in ("0", "-3", "abc", "1e3")],
    *[Case(f"speed-{v}", ["serve", "--speed", v], "--speed") for v in ("0", "-1", "nan", "inf", "1e9")],
    *[Case(f"port-{v}", ["serve", "--port", v], "--port") for v in ("99999", "0", "abc", "-80")],
    *[
        Case(f"seed-{c}-{v}", [c, *a, "--seed", v], "--seed")
        for v in ("-1", "x")
        for c, a in (("simulate", ["make a salad"]), ("bench", []))
    ],
    *[Case(f"workers-{v}", ["bench", "--workers", v], "--workers") for v in ("-1", "0", "many")],
]

PROBLEMS = [
    *[
        problem_case(f"duration-{n}", ("tasks", 0, "duration", "human"), v, e)
        for n, v, e in (
            ("nan", NAN, "finite"),
            ("inf", INF, "finite"),
            ("-inf", -INF, "finite"),
            ("1e308", 1e308, "over the limit"),
            ("1e15", 1e15, "over the limit"),
            ("negative", -1, "negative"),
            ("string", "abc", "valid number"),
            ("null", None, "valid number"),
            ("list", [1], "valid number"),
        )
    ],
    *[
        problem_case(f"now-{n}", ("now",), v, e)
        for n, v, e in (
            ("inf", INF, "finite"),
            ("nan", NAN, "finite"),
            ("negative", -1, "greater than or equal"),
            ("1e308", 1e308, "over the limit"),
            ("string", "soon", "valid number"),
        )
    ],
    *[
        problem_case(f"travel-start-{n}", ("travel",), {"robot": {"from_start": {"a": v}}}, e)
        for n, v, e in (("nan", NAN, "finite"), ("negative", -2, "negative"), ("inf", INF, "finite"))
    ],
    *[
        problem_case(f"travel-between-{n}", ("travel",), {"robot": {"between": [["a", "b", v]]}}, e)
        for n, v, e in (
            ("nan", NAN, "finite"),
            ("negative", -2, "negative"),
            ("huge", 1e20, "over the limit"),
        )
    ],
    *[
        problem_case(f"available-{n}", ("available_from",), {"human": v}, e)
        for n, v, e in (("nan", NAN, "finite"), ("inf", INF, "finite"), ("negative", -5, "negative"))
    ],
    problem_case(
        "running-nan", ("running",), [{"task": "pickup_Knife", "agent": "human", "remaining": NAN}], "finite"
    ),
    problem_case(
        "running-unknown", ("running",), [{"task": "x", "agent": "human", "remaining": 1}], "running"
    ),
    problem_case("done-unknown", ("done",), ["nothing"], "done task"),
    problem_case("dep-unknown", ("deps", 0), ["pickup_Knife", "nothing"], "unknown task"),
    problem_case(
        "dep-cycle", ("deps",), [["pickup_Knife", "pickup_Bowl"], ["pickup_Bowl", "pickup_Knife"]], "cycle"
    ),
    problem_case("dep-triple", ("deps", 0), ["a", "b", "c"], "deps"),
    problem_case("dup-task", ("tasks", 1, "id"), "pickup_Knife", "appears twice"),
    problem_case("dup-agent", ("agents", 1, "id"), "human", "appears twice"),
    problem_case("no-agents", ("agents",), [], "at least 1"),
    problem_case("no-tasks-key", ("tasks",), ..., "tasks"),
    problem_case("unknown-key", ("colour",), "red", "unknown key"),
    problem_case("unknown-kind", ("agents", 0, "kind"), "alien", "kind"),
    problem_case("duration-unknown-agent", ("tasks", 0, "duration", "ghost"), 1.0, "unknown agent"),
    problem_case("tasks-not-list", ("tasks",), "all of them", "tasks"),
    problem_case("empty-task-id", ("tasks", 0, "id"), "", "at least 1"),
    problem_case("too-many-tasks", ("now",), 0, "over the limit of 3", {"HERON_MAX_TASKS": "3"}),
    problem_case("too-many-agents", ("now",), 0, "over the limit of 1", {"HERON_MAX_AGENTS": "1"}),
    problem_case("bad-limit-env", ("now",), 0, "heron_max_tasks", {"HERON_MAX_TASKS": "lots"}),
    problem_case("zero-limit-env", ("now",), 0, "heron_max_tasks", {"HERON_MAX_TASKS": "0"}),
    problem_case("escape-in-dep", ("deps", 0), ["pickup_Knife", "evil\x1b[31m\nline"], "unknown task"),
    Case("problem-is-list", ["solve", "p.json"], "json object", {"p.json": [PROBLEM]}),
    Case("problem-is-number", ["solve", "p.json"], "json object", {"p.json": 42}),
]

FILES = [
    Case("missing-file", ["solve", "nope.json"], "not found"),
    Case("directory", ["solve", "d"], "is a directory", {"d/": None}),
    Case("dev-null", ["solve", "/dev/null"], "not a regular file"),
    Case("empty-file", ["solve", "p.json"], "is empty", {"p.json": ""}),
    Case("whitespace-file", ["solve", "p.json"], "is empty", {"p.json": " \n\t\n"}),
    Case("not-utf8", ["solve", "p.json"], "line 2, column 4", {"p.json": b'{\n  "\xff": 1}'}),
    Case("latin1", ["solve", "p.json"], "not utf-8", {"p.json": '{"agents": "caf\xe9"}'.encode("latin-1")}),
    Case("malformed-json", ["solve", "p.json"], "line 1, column", {"p.json": "{agents: 1}"}),
    Case("truncated-json", ["solve", "p.json"], "malformed json", {"p.json": json.dumps(PROBLEM)[:200]}),
    Case("deep-json", ["solve", "p.json"], "nested deeper", {"p.json": "[" * 100_000 + "]" * 100_000}),
    Case("deepish-json", ["solve", "p.json"], "nested deeper", {"p.json": "[" * 100 + "]" * 100}),
    Case("deep-object", ["solve", "p.json"], "nested deeper", {"p.json": '{"a":' * 80 + "1" + "}" * 80}),
    Case(
        "bom",
        ["solve", "p.json"],
        "malformed json",
        {"p.json": b"\xef\xbb\xbf" + json.dumps(PROBLEM).encode()},
    ),
    Case("nul-bytes", ["solve", "p.json"], "malformed json", {"p.json": b"\x00\x00\x00"}),
    Case(
        "too-big", ["solve", "p.json"], "over the limit", {"p.json": PROBLEM}, {"HERON_MAX_FILE_BYTES": "100"}
    ),
    Case("yaml-malformed", ["solve", "p.yaml"], "malformed yaml", {"p.yaml": "agents: [\n  - id: x\n kind"}),
    Case("yaml-deep", ["solve", "p.yaml"], "nested", {"p.yaml": "[" * 5000 + "]" * 5000}),
    Case("yaml-nan", ["solve", "p.yaml"], "finite", {"p.yaml": json.dumps(PROBLEM).replace("6.4", ".nan")}),
    Case("yaml-scalar", ["solve", "p.yaml"], "json object", {"p.yaml": "just words"}),
    Case("graph-missing", ["plan", "--graph", "nope.json"], "not found"),
    Case("graph-directory", ["plan", "--graph", "d"], "is a directory", {"d/": None}),
    Case("graph-dev-null", ["plan", "--graph", "/dev/null"], "not a regular file"),
    Case("agents-missing", ["plan", "make a salad", "--agents", "nope.json"], "not found"),
    Case(
        "agents-not-utf8",
        ["plan", "make a salad", "--agents", "t.json"],
        "not utf-8",
        {"t.json": b"\xfe\xfe"},
    ),
    Case("scene-directory", ["plan", "make a salad", "--scene", "d"], "is a directory", {"d/": None}),
]


def scene_case(name: str, path: tuple, value: Any, expect: str) -> Case:
    data = mutated(SCENE, path, value)
    return Case(f"scene-{name}", ["scenes", "show", "s.json"], expect, {"s.json": data})


SCENES = [
    scene_case("nan-x", ("objects", 0, "position", "x"), NAN, "finite"),
    scene_case("inf-z", ("objects", 0, "position", "z"), INF, "finite"),
    scene_case("huge-y", ("objects", 0, "position", "y"), 1e308, "beyond"),
    scene_case("start-nan", ("agent_start", "x"), NAN, "finite"),
    scene_case("grid-inf", ("reachable_positions", 0, "z"), -INF, "finite"),
    scene_case("grid-huge", ("reachable_positions", 0, "x"), 1e12, "beyond"),
    scene_case("no-start", ("agent_start",), ..., "agent_start"),
    scene_case("no-objects", ("objects",), [], "no objects"),
    scene_case("dup-object", ("objects",), [SCENE_OBJ, SCENE_OBJ], "appears twice"),
    scene_case("unknown-key", ("lights",), "on", "unknown key"),
    scene_case("position-string", ("objects", 0, "position"), "here", "position"),
    Case("scene-is-list", ["scenes", "show", "s.json"], "json object", {"s.json": [SCENE]}),
    Case("scene-unknown-name", ["scenes", "show", "FloorPlan999"], "unknown scene"),
    Case("scene-missing-file", ["scenes", "show", "nope.json"], "not found"),
    Case("scene-not-utf8", ["scenes", "show", "s.json"], "not utf-8", {"s.json": b'{"scene": "\xc3\x28"}'}),
    Case(
        "plan-scene-nan",
        ["plan", "make a salad", "--scene", "s.json"],
        "finite",
        {"s.json": mutated(SCENE, ("agent_start", "z"), NAN)},
    ),
]


def team_case(name: str, data: Any, expect: str) -> Case:
    return Case(
        f"team-{name}",
        ["plan", "--graph", "g.json", "--agents", "t.json"],
        expect,
        {"g.json": GRAPH, "t.json": data},
    )


TEAMS = [
    team_case("robot-null-arm", mutated(TEAM, ("agents", 1, "arm"), None), "needs an arm: leave 'arm' out"),
    team_case("hand-phase", mutated(TEAM, ("agents", 0, "hand_times"), {"chop": 18}), "no hand phase 'chop'"),
    team_case("human-arm", mutated(TEAM, ("agents", 0, "arm"), {}), "which only a robot uses"),
    team_case("robot-hands", mutated(TEAM, ("agents", 1, "hand_times"), {"cut": 1}), "only a person uses"),
    team_case("negative-speed", mutated(TEAM, ("agents", 0, "base"), {"max_linear_velocity": -1}), "greater"),
    team_case("nan-speed", mutated(TEAM, ("agents", 0, "base"), {"max_linear_velocity": NAN}), "finite"),
    team_case("inf-reach", mutated(TEAM, ("agents", 1, "arm", "max_reach"), INF), "finite"),
    team_case("dup-ids", mutated(TEAM, ("agents", 1, "id"), "human"), "appears twice"),
    team_case("bad-id", mutated(TEAM, ("agents", 0, "id"), "bad id!"), "pattern"),
    team_case("unknown-key", mutated(TEAM, ("agents", 0, "wings"), 2), "unknown key"),
    team_case("a-number", 7, "team file"),
    team_case("empty", {"agents": []}, "at least 1"),
    team_case("hand-negative", mutated(TEAM, ("agents", 0, "hand_times"), {"cut": -3}), "negative"),
    team_case("hand-nan", mutated(TEAM, ("agents", 0, "hand_times"), {"slice": NAN}), "finite"),
    Case(
        "team-too-many",
        ["plan", "--graph", "g.json", "--agents", "t.json"],
        "over the limit",
        {"g.json": GRAPH, "t.json": TEAM},
        {"HERON_MAX_AGENTS": "1"},
    ),
]


def graph_case(name: str, data: Any, expect: str) -> Case:
    return Case(f"graph-{name}", ["plan", "--graph", "g.json"], expect, {"g.json": data})


GRAPHS = [
    graph_case("unknown-verb", mutated(GRAPH, ("tasks", 0), "juggle_Knife"), "unknown verb"),
    graph_case("empty-tasks", mutated(GRAPH, ("tasks",), []), "non-empty list"),
    graph_case("tasks-string", mutated(GRAPH, ("tasks",), "pickup_Knife"), "non-empty list"),
    graph_case("deps-string", mutated(GRAPH, ("dependencies",), "none"), "must be a list"),
    graph_case("dep-triple", mutated(GRAPH, ("dependencies", 0), ["a", "b", "c"]), "pair"),
    graph_case("dep-nested", mutated(GRAPH, ("dependencies", 0), [["pickup_Knife"], "x"]), "pair"),
    graph_case("dep-number", mutated(GRAPH, ("dependencies", 0), 5), "pair"),
    graph_case(
        "cycle",
        {
            "tasks": ["pickup_Knife", "pickup_Bowl"],
            "dependencies": [["pickup_Knife", "pickup_Bowl"], ["pickup_Bowl", "pickup_Knife"]],
        },
        "cycle",
    ),
    graph_case("self-dep", mutated(GRAPH, ("dependencies", 0), ["pickup_Knife", "pickup_Knife"]), "itself"),
    graph_case("unknown-dep", mutated(GRAPH, ("dependencies", 0), ["pickup_Knife", "fly_Away"]), "unknown"),
    graph_case("extra-key", mutated(GRAPH, ("notes",), "hi"), "unknown key"),
    graph_case("task-int", mutated(GRAPH, ("tasks", 0), 3), "non-empty string"),
    graph_case("task-null", mutated(GRAPH, ("tasks", 0), None), "non-empty string"),
    graph_case("name-too-long", mutated(GRAPH, ("tasks", 0), "pickup_" + "A" * 500), "longer than"),
    graph_case("huge-suffix", mutated(GRAPH, ("tasks", 0), "pickup_Knife_" + "9" * 90), "pickup_knife"),
    graph_case(
        "not-in-scene", mutated(GRAPH, ("tasks",), [*GRAPH["tasks"], "pickup_Unicorn"]), "unknown object"
    ),
    graph_case("is-list", GRAPH["tasks"], "json object"),
    graph_case("duplicate", mutated(GRAPH, ("tasks", 1), "pickup_Knife"), "appears twice"),
    graph_case("lowercase-object", mutated(GRAPH, ("tasks", 0), "pickup_knife"), "object type"),
    graph_case(
        "put-in-itself",
        {"tasks": ["pickup_Apple", "put_Apple_in_Apple"], "dependencies": []},
        "sub-task 'put_Apple_in_Apple': the Apple cannot be put in itself",
    ),
    Case(
        "graph-too-many",
        ["plan", "--graph", "g.json"],
        "over the limit",
        {"g.json": GRAPH},
        {"HERON_MAX_TASKS": "4"},
    ),
]


def _log_lines() -> list[str]:
    """A real event log of a short simulated trial (written once per test session)."""
    if not _LOG:
        from heron import api

        path = Path(__file__).parent / ".salad_log.jsonl.tmp"
        api.simulate("make a salad", seed=0, time_limit=0.5, log=path)
        _LOG.extend(path.read_text().splitlines())
        path.unlink()
    return list(_LOG)


_LOG: list[str] = []


def log_case(name: str, edit, expect: str) -> Case:
    return Case(f"replay-{name}", ["replay", "log.jsonl"], expect, {"log.jsonl": ("log", edit)})


def _set_event(lines: list[str], kind: str, key: str, value: Any) -> list[str]:
    out, done = [], False
    for line in lines:
        rec = json.loads(line)
        if not done and rec.get("type") == kind:
            rec = {**rec, key: value} if value is not ... else {k: v for k, v in rec.items() if k != key}
            done = True
            line = json.dumps(rec)
        out.append(line)
    return out


def _swap_times(lines: list[str]) -> list[str]:
    idx = [i for i, line in enumerate(lines) if json.loads(line)["type"] == "task_done"]
    out = list(lines)
    rec = json.loads(out[idx[-1]])
    out[idx[-1]] = json.dumps({**rec, "t": 0.5})
    return out


REPLAYS = [
    Case("replay-missing", ["replay", "nope.jsonl"], "not found"),
    Case("replay-directory", ["replay", "d"], "is a directory", {"d/": None}),
    Case("replay-garbage", ["replay", "log.jsonl"], "not valid json", {"log.jsonl": "hello world\n"}),
    Case("replay-empty", ["replay", "log.jsonl"], "no header line", {"log.jsonl": ""}),
    Case("replay-binary", ["replay", "log.jsonl"], "not utf-8", {"log.jsonl": b"\x89PNG\r\n\x1a\n\xff"}),
    Case("replay-array", ["replay", "log.jsonl"], "not a json object", {"log.jsonl": "[1, 2]\n"}),
    log_case("header-only", lambda ls: ls[:1], "ends early"),
    log_case("cut-in-half", lambda ls: ls[: len(ls) // 2], "ends early"),
    log_case("cut-mid-line", lambda ls: [*ls[:-1], ls[-1][: len(ls[-1]) // 2]], "not valid json"),
    log_case("no-header", lambda ls: ls[1:], "no header line"),
    log_case("unknown-agent", lambda ls: _set_event(ls, "task_started", "agent", "ghost"), "unknown agent"),
    log_case("missing-agent", lambda ls: _set_event(ls, "task_started", "agent", ...), "agent: field"),
    log_case("missing-task", lambda ls: _set_event(ls, "task_started", "task", ...), "task: field required"),
    log_case("unknown-task", lambda ls: _set_event(ls, "task_started", "task", "pickup_Moon"), "not in"),
    log_case("nan-time", lambda ls: _set_event(ls, "task_started", "t", NAN), "t: must be a finite number"),
    log_case("string-time", lambda ls: _set_event(ls, "task_done", "t", "later"), "t: input should be"),
    log_case("out-of-order", _swap_times, "time order"),
    log_case(
        "unknown-type", lambda ls: _set_event(ls, "task_done", "type", "teleport"), "unknown event type"
    ),
    log_case("second-header", lambda ls: [ls[0], *ls], "second header"),
    log_case("after-final", lambda ls: [*ls, ls[3]], "ends early"),
    log_case(
        "header-no-team",
        lambda ls: [json.dumps({k: v for k, v in json.loads(ls[0]).items() if k != "team"}), *ls[1:]],
        "lacks team",
    ),
    log_case(
        "header-bad-scene",
        lambda ls: [json.dumps({**json.loads(ls[0]), "scene": "FloorPlan999"}), *ls[1:]],
        "unknown scene",
    ),
    log_case(
        "done-never-started",
        lambda ls: [ls[0], *(x for x in ls[1:] if '"task_started"' not in x)],
        "never started",
    ),
    log_case("pause-negative", lambda ls: _set_event(ls, "task_done", "paused", -4), "paused: input"),
]


def _truncated_db(folder: Path) -> bytes:
    path = folder / "full.sqlite"
    db = sqlite3.connect(path)
    db.execute(
        "CREATE TABLE trials (task TEXT, method TEXT, trial INTEGER, llm TEXT, seed INTEGER, "
        "mode TEXT, result TEXT)"
    )
    db.executemany(
        "INSERT INTO trials VALUES (?, ?, ?, '', 0, 'none', ?)",
        [("salad", "heron", i, "x" * 3000) for i in range(40)],
    )
    db.commit()
    db.close()
    data = path.read_bytes()
    path.unlink()
    return data[: len(data) // 2]


OUTPUTS = [
    Case(
        "gantt-bad-type",
        ["plan", "--graph", "g.json", "--gantt", "x.xyz"],
        "unknown file type",
        {"g.json": GRAPH},
    ),
    Case(
        "gantt-no-suffix", ["solve", "p.json", "--gantt", "chart"], "unknown file type", {"p.json": PROBLEM}
    ),
    Case(
        "gantt-missing-dir",
        ["solve", "p.json", "--gantt", "no/such/g.png"],
        "does not exist",
        {"p.json": PROBLEM},
    ),
    Case(
        "gantt-proc", ["solve", "p.json", "--gantt", "/proc/heron.png"], "cannot write", {"p.json": PROBLEM}
    ),
    Case(
        "gantt-is-dir",
        ["solve", "p.json", "--gantt", "d.png"],
        "is a directory",
        {"p.json": PROBLEM, "d.png/": None},
    ),
    Case("simulate-gantt-type", ["simulate", "make a salad", "--gantt", "x.gif"], "unknown file type"),
    Case("log-missing-dir", ["simulate", "make a salad", "--log", "no/log.jsonl"], "does not exist"),
    Case("log-proc", ["simulate", "make a salad", "--log", "/proc/heron.jsonl"], "cannot write"),
    Case("log-is-dir", ["simulate", "make a salad", "--log", "d"], "is a directory", {"d/": None}),
    Case("export-missing-dir", ["export", "make a salad", "--out", "no/x.json"], "does not exist"),
    Case("export-proc", ["export", "make a salad", "--out", "/proc/x.json"], "cannot write"),
    Case("export-dev", ["export", "make a salad", "--out", "/dev/null"], "not a regular file"),
    Case("bench-out-file", ["bench", "--tasks", "salad", "--out", "f"], "is a file", {"f": "x"}),
    Case("bench-out-proc", ["bench", "--tasks", "salad", "--out", "/proc/heron-bench"], "--out"),
    Case(
        "bench-resume-garbage",
        ["bench", "--tasks", "salad", "--methods", "heron", "--out", "b", "--resume"],
        "not a readable heron result store",
        {"b/results.sqlite": "this is not sqlite" * 100},
    ),
    Case(
        "bench-resume-truncated",
        ["bench", "--tasks", "salad", "--methods", "heron", "--out", "b", "--resume"],
        "not a readable heron result store",
        {"b/results.sqlite": ("db", None)},
    ),
]

LLM = [
    Case(
        f"llm-timeout-{v or 'empty'}",
        ["plan", "make a salad", "--llm", "m"],
        "heron_llm_timeout",
        {},
        {"HERON_LLM_BASE_URL": "http://127.0.0.1:9/v1", "HERON_LLM_TIMEOUT": v},
    )
    for v in ("abc", "-1", "0", "nan", "inf", "1e9")
] + [
    Case(
        "llm-no-base-url",
        ["plan", "make a salad", "--llm", "m"],
        "heron_llm_base_url",
        {},
        {"HERON_LLM_BASE_URL": ""},
    ),
]

CATALOGUE = [*USAGE, *PROBLEMS, *FILES, *SCENES, *TEAMS, *GRAPHS, *REPLAYS, *OUTPUTS, *LLM]


def _materialise(case: Case, folder: Path) -> dict[Path, bytes]:
    """Write the case's input files; return what each file holds."""
    written: dict[Path, bytes] = {}
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if name.endswith("/"):
            path.mkdir(exist_ok=True)
            continue
        if isinstance(content, tuple) and content[0] == "log":
            data = ("\n".join(content[1](_log_lines())) + "\n").encode()
        elif isinstance(content, tuple) and content[0] == "db":
            data = _truncated_db(folder)
        elif isinstance(content, bytes):
            data = content
        elif isinstance(content, str):
            data = content.encode()
        else:
            data = json.dumps(content).encode()
        path.write_bytes(data)
        written[path] = data
    return written


def _tree(folder: Path) -> set[Path]:
    return {p for p in folder.rglob("*")}


def test_the_catalogue_is_large_and_ids_are_unique():
    ids = [c.id for c in CATALOGUE]
    assert len(ids) >= 150
    assert len(set(ids)) == len(ids)


@pytest.mark.parametrize("case", CATALOGUE, ids=lambda c: c.id)
def test_bad_input_is_one_line_and_exit_2(case: Case, tmp_path, monkeypatch, capsys):
    from heron.cli import main

    monkeypatch.chdir(tmp_path)
    for var, value in case.env.items():
        monkeypatch.setenv(var, value)
    inputs = _materialise(case, tmp_path)
    before = _tree(tmp_path)
    monkeypatch.setattr(sys, "argv", ["heron", *case.args])
    with pytest.raises(SystemExit) as exit_info:
        main()
    out, err = capsys.readouterr()
    lines = [line for line in err.splitlines() if line.strip()]
    assert exit_info.value.code == 2, (out, err)
    assert len(lines) == 1, err
    assert lines[0].startswith("error: ")
    assert "\x1b" not in err
    assert "Traceback" not in out + err
    assert case.expect.lower() in lines[0].lower(), lines[0]
    assert _tree(tmp_path) == before, "a file was left behind"
    assert all(path.read_bytes() == data for path, data in inputs.items())
    if case.id.startswith(("gantt-", "log-", "export-", "simulate-gantt")):
        assert "Makespan" not in out, "the output path must be checked before the plan prints"


@pytest.mark.parametrize(
    "argv", [["plan", "--bogus"], ["nonsense"], ["solve"], ["bench", "--trials", "0"], []]
)
def test_main_catches_the_usage_error_class_this_typer_raises(argv):
    """Whatever click typer uses (its vendored copy since 0.2x, or click itself before), the
    class it raises for a usage error is one `main` turns into exit 2."""
    from heron.cli import _usage_error_classes, app

    with pytest.raises(Exception) as raised:  # the class is what is under test
        app(args=argv, prog_name="heron", standalone_mode=False)
    assert isinstance(raised.value, _usage_error_classes()), type(raised.value).__mro__
