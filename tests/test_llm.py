"""The LLM path against a local fake server that replays recorded and bad answers."""

import json
import os
import subprocess
import sys

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heron.api import plan
from heron.decompose.llm import LLMDecomposer, check_decomposition
from heron.decompose.recipes import DecompositionError
from heron.estimate.llm import LLMEstimator
from heron.llm import LLMClient, LLMError, extract_json
from heron.tasks import VERBS, SubTask
from tests.conftest import EXAMPLES
from tests.fake_llm import FakeLLM, recorded

PAPER_GRAPH = json.loads(recorded("paper_decomposition_fp1.json"))
_EST = json.loads(recorded("paper_estimate.json"))
for _part in ("capability", "mani_time"):  # FloorPlan1 knife drawer is opened too
    if _part in _EST:
        _EST[_part]["open_Drawer"] = _EST[_part]["pickup_Knife"]
PAPER_EST = json.dumps(_EST)


@pytest.fixture
def llm_env(monkeypatch):
    def use(server: FakeLLM, timeout: float = 5.0):
        monkeypatch.setenv("HERON_LLM_BASE_URL", server.url)
        monkeypatch.setenv("HERON_LLM_TIMEOUT", str(timeout))

    return use


def bad(**changes) -> str:
    data = json.loads(recorded("paper_decomposition_fp1.json"))
    data.update(changes)
    return json.dumps(data)


def test_paper_answers_reproduce_the_paper_graph_and_a_valid_schedule(llm_env):
    # The paper's answer (11 sub-tasks) forgets that FloorPlan1's knife lies in a closed
    # drawer: executed in the symbolic world it fails, so the model is asked again with
    # that error; its corrected answer (the same graph plus open_Drawer) is used.
    paper = recorded("paper_decomposition.json")
    script = [
        {"content": paper},
        {"content": recorded("paper_decomposition_fp1.json")},
        {"content": PAPER_EST},
    ]
    with FakeLLM(script) as server:
        llm_env(server)
        result = plan("make a salad", "FloorPlan1", llm="gpt-5")
    assert "inside the closed Drawer" in server.requests[1]["messages"][-1]["content"]
    assert set(result.graph.ids()) == set(PAPER_GRAPH["tasks"]) and len(result.graph.tasks) == 12
    assert set(result.graph.deps) == {tuple(d) for d in PAPER_GRAPH["dependencies"]}
    assert result.schedule.status == "OPTIMAL"  # plan() validated the schedule
    # The model's slicing time (25 s) matches physics and is used; the robot may not slice.
    assert result.problem.task("slice_Tomato").duration == {"human": 25.0}
    assert len(server.requests) == 3
    assert server.requests[0]["response_format"]["type"] == "json_schema"
    assert "make a salad" in server.requests[0]["messages"][0]["content"]


def test_an_llm_may_answer_with_goal_conditions_that_heron_plans(llm_env, fp1):
    answer = json.dumps({"goal": ["Egg cooked", "Egg in Pan"]})
    with FakeLLM([{"content": answer}]) as server:
        llm_env(server)
        graph = LLMDecomposer(model="m").decompose("make me a fried egg", fp1)
    assert {"pickup_Pan", "pickup_Egg", "put_Egg_in_Pan", "Heat_Pan_by_StoveBurner"} <= set(graph.ids())
    assert [str(c) for c in graph.goal.conditions][:2] == ["Egg cooked", "Egg in Pan"]
    with FakeLLM([{"content": json.dumps({"goal": ["Egg sautéed"]})}] * 2) as server:
        llm_env(server)
        with pytest.raises(DecompositionError, match="Egg sautéed"):
            LLMDecomposer(model="m").decompose("make me a fried egg", fp1)


def test_cli_plan_with_llm(run_cli, llm_env):
    with FakeLLM([{"content": recorded("paper_decomposition_fp1.json")}, {"content": PAPER_EST}]) as server:
        llm_env(server)
        code, out, err = run_cli("plan", "make a salad", "--llm", "gpt-5", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert len(data["tasks"]) == 12 and data["schedule"]["status"] == "OPTIMAL"


@pytest.mark.parametrize(
    ("first", "problem_text"),
    [
        (
            "Here is the plan you asked for:\n```json\n"
            + recorded("paper_decomposition_fp1.json")
            + "\n```\nEnjoy!",
            None,
        ),
        (recorded("paper_decomposition_fp1.json")[:200], "not valid JSON"),
        (bad(tasks=[*PAPER_GRAPH["tasks"], "crack_Egg"]), "unknown verb 'crack'"),
        (bad(tasks=[*PAPER_GRAPH["tasks"], "open_Oven"]), "unknown object 'Oven'"),
        (bad(dependencies=[*PAPER_GRAPH["dependencies"], ["put_Apple_in_Bowl", "pickup_Apple"]]), "cycle"),
        ("", "answered nothing"),
        ('{"tasks": []}', "non-empty list"),
    ],
)
def test_bad_decompositions_are_repaired_by_asking_once_more(llm_env, fp1, first, problem_text):
    with FakeLLM([{"content": first}, {"content": recorded("paper_decomposition_fp1.json")}]) as server:
        llm_env(server)
        decomposer = LLMDecomposer(model="m")
        graph = decomposer.decompose("make a salad", fp1)
    assert set(graph.ids()) == set(PAPER_GRAPH["tasks"])
    if problem_text is None:  # prose around the JSON is fine: no second question
        assert len(server.requests) == 1
    else:
        assert len(server.requests) == 2
        repair = server.requests[1]["messages"][-1]["content"]
        assert problem_text in repair
        assert any(problem_text in n for n in decomposer.notes)


def test_twice_bad_falls_back_to_recipes_or_fails_clearly(llm_env, fp1):
    oven = bad(tasks=[*PAPER_GRAPH["tasks"], "open_Oven"])
    with FakeLLM([{"content": oven}, {"content": oven}]) as server:
        llm_env(server)
        d = LLMDecomposer(model="m")
        graph = d.decompose("make a salad", fp1)
    assert "open_Drawer" in graph.ids()  # the embedded recipe's graph for FloorPlan1
    assert any("embedded recipe" in n for n in d.notes)
    with FakeLLM([{"content": oven}, {"content": oven}]) as server:
        llm_env(server)
        with pytest.raises(DecompositionError) as err:
            LLMDecomposer(model="m").decompose("make sushi", fp1)
    assert "Oven" in str(err.value) and "no recipe" in str(err.value)


def test_the_fallback_notes_are_printed_once(llm_env):
    # Run as a process: under pytest a log handler would swallow the stray log line that
    # doubled each note (Python prints an unhandled warning on stderr by itself).
    oven = bad(tasks=[*PAPER_GRAPH["tasks"], "open_Oven"])
    with FakeLLM([{"content": oven}, {"content": oven}] + [{"status": 500}] * 4) as server:
        llm_env(server)
        run = subprocess.run(
            [sys.executable, "-m", "heron.cli", "plan", "make a salad", "--llm", "m"],
            capture_output=True, text=True, timeout=120, env=os.environ,
        )
    assert run.returncode == 0, run.stderr
    lines = run.stderr.splitlines()
    assert lines == [
        "note: LLM decomposition unusable (sub-task 'open_Oven': unknown object 'Oven' in scene FloorPlan1); "
        "using the embedded recipe instead",
        "note: LLM estimate unusable (the LLM server answered HTTP 500: fail); physics estimates used",
    ]


@pytest.mark.parametrize(
    "script",
    [[{"status": 500}, {"status": 500}], [{"sleep": 2.0}, {"sleep": 2.0}]],
    ids=["http500", "timeout"],
)
def test_server_failures_fall_back_without_hanging(llm_env, fp1, script):
    with FakeLLM(script) as server:
        llm_env(server, timeout=0.5)
        d = LLMDecomposer(model="m")
        graph = d.decompose("make a salad", fp1)
    assert len(graph.tasks) == 12
    note = d.notes[-1]
    assert ("HTTP 500" in note) or ("no answer within" in note)
    assert len(server.requests) <= 2  # the SDK's one bounded retry, never a loop


def test_server_without_structured_output_gets_plain_json(llm_env, fp1):
    with FakeLLM([{"reject_schema": True, "content": recorded("paper_decomposition_fp1.json")}]) as server:
        llm_env(server)
        graph = LLMDecomposer(model="m").decompose("make a salad", fp1)
    assert len(graph.tasks) == 12
    assert "response_format" in server.requests[0] and "response_format" not in server.requests[1]


def test_estimator_overrules_unsafe_capability_and_implausible_times(llm_env, fp1):
    est = json.loads(PAPER_EST)
    est["capability"]["slice_Tomato"] = {"robot": 1, "human": 1}
    est["mani_time"]["pickup_Bowl"] = 300.0
    from heron.agents import default_team
    from heron.api import load_graph

    graph = load_graph(EXAMPLES / "salad_graph.json")
    with FakeLLM([{"content": json.dumps(est)}]) as server:
        llm_env(server)
        estimator = LLMEstimator(model="m")
        result = estimator.estimate(graph, fp1, default_team())
    assert "robot" not in result.problem.task("slice_Tomato").duration
    note = next(n for n in result.notes if n.task == "slice_Tomato" and n.agent == "robot")
    assert "overruled" in note.reason and "knife" in note.reason
    assert any("pickup_Bowl" in n and "outside" in n for n in estimator.notes)
    from heron.estimate.physics import PhysicsEstimator

    physics = PhysicsEstimator().estimate(graph, fp1, default_team())
    assert result.problem.task("pickup_Bowl").duration == physics.problem.task("pickup_Bowl").duration


def test_an_llm_time_shorter_than_the_cooking_falls_back_to_physics(llm_env):
    # Within the band around physics (902 s), but less than the 900 s the pot cooks on
    # its own: the task cannot be shorter than its process, so physics is used.
    from heron.agents import default_team
    from heron.api import benchmark_scene, benchmark_task
    from heron.decompose.recipes import RecipeDecomposer
    from heron.estimate.physics import PhysicsEstimator

    scene = benchmark_scene("chicken")
    graph = RecipeDecomposer().decompose(benchmark_task("chicken")["goal"], scene)
    physics = PhysicsEstimator().estimate(graph, scene, default_team())
    heat = physics.problem.task("Heat_Pot_by_StoveBurner")
    assert heat.unattended == 900.0
    answer = {
        "capability": {t: {"robot": 1, "human": 1} for t in graph.ids()},
        "mani_time": {t: 400.0 if t == heat.id else 5.0 for t in graph.ids()},
    }
    with FakeLLM([{"content": json.dumps(answer)}]) as server:
        llm_env(server)
        estimator = LLMEstimator(model="m")
        result = estimator.estimate(graph, scene, default_team())
    assert result.problem.task(heat.id).duration == heat.duration
    assert any(heat.id in n and "shorter than the 900 s of cooking" in n for n in estimator.notes)


def test_garbage_estimates_fall_back_to_physics(llm_env, fp1):
    from heron.agents import default_team
    from heron.api import load_graph

    graph = load_graph(EXAMPLES / "salad_graph.json")
    with FakeLLM([{"content": "I cannot help"}, {"content": '{"capability": 3}'}]) as server:
        llm_env(server)
        estimator = LLMEstimator(model="m")
        result = estimator.estimate(graph, fp1, default_team())
    assert any("physics estimates used" in n for n in estimator.notes)
    assert result.problem.task("slice_Tomato").duration == {"human": 25.0}


def test_extract_json_and_missing_configuration(monkeypatch):
    assert extract_json('noise {"a": 1} trailing') == {"a": 1}
    with pytest.raises(LLMError, match="not valid JSON"):
        extract_json('{"a": ')
    monkeypatch.delenv("HERON_LLM_BASE_URL", raising=False)
    with pytest.raises(LLMError, match="HERON_LLM_BASE_URL"):
        LLMClient(model="m")


def test_cache_avoids_repeated_calls(llm_env):
    cache: dict[str, str] = {}
    with FakeLLM([{"content": '{"x": 1}'}]) as server:
        llm_env(server)
        client = LLMClient(model="m", cache=cache)
        msgs = [{"role": "user", "content": "hi"}]
        assert client.chat(msgs) == client.chat(msgs) == '{"x": 1}'
    assert len(server.requests) == 1


names = st.one_of(
    st.text(max_size=30),
    st.builds(
        lambda v, o, t: f"{v}_{o}_in_{t}",
        st.sampled_from(["put", "crack", "Heat", "stir"]),
        st.sampled_from(["Tomato", "Oven", "egg", "Apple"]),
        st.sampled_from(["Bowl", "Oven", "Pan"]),
    ),
    st.builds(
        lambda v, o: f"{v}_{o}",
        st.sampled_from(["pickup", "slice", "open", "fry"]),
        st.sampled_from(["Tomato", "Oven", "Knife", "Dragon", "Fridge"]),
    ),
)


@settings(max_examples=150, deadline=None)
@given(
    tasks=st.lists(names, min_size=1, max_size=6),
    deps=st.lists(st.tuples(st.integers(0, 5), st.integers(0, 5)), max_size=6),
)
def test_no_answer_can_emit_actions_or_objects_outside_the_scene(fp1, tasks, deps):
    answer = {
        "tasks": tasks,
        "dependencies": [[tasks[a % len(tasks)], tasks[b % len(tasks)]] for a, b in deps],
    }
    graph, problems = check_decomposition(answer, fp1)
    if graph is None:
        assert problems
        return
    for task in graph.tasks:
        assert task.verb in VERBS
        assert all(fp1.has_type(t) for t in task.objects())
        assert SubTask.parse(task.id) == task
