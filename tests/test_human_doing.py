"""`heron plan --human-doing TASK`: a person can be doing any step whose predecessors are
done, so the plan takes those as done and the step as running on the human."""

from __future__ import annotations

import json

import pytest

from heron.agents import Team
from heron.api import plan
from heron.errors import ProblemError
from heron.estimate import Estimate
from heron.estimate.physics import PhysicsEstimator
from heron.problem import schedule_violations
from heron.scene import Scene
from heron.tasks import TaskGraph

# the salad's graph in FloorPlan1 (`heron plan "make a salad" --json`): slice_Apple waits for
# pickup_Knife and pickup_Apple, and pickup_Knife for open_Drawer (the knife is in a drawer)
BEFORE_SLICE_APPLE = {"open_Drawer", "pickup_Knife", "pickup_Apple"}


def test_a_later_step_runs_on_the_human_after_the_steps_before_it(run_cli):
    code, out, err = run_cli("plan", "make a salad", "--human-doing", "slice_Apple", "--json")
    assert code == 0, err
    data = json.loads(out)
    entries = {e["task"]: e for e in data["schedule"]["entries"]}
    assert set(entries) == set(data["tasks"]) - BEFORE_SLICE_APPLE
    now = entries["slice_Apple"]
    assert (now["agent"], now["start"]) == ("human", 0.0)
    assert any("taken as done: open_Drawer, pickup_Knife, pickup_Apple" in n for n in data["notes"])


def test_the_planned_problem_has_the_steps_before_done_and_stays_valid():
    result = plan("make a salad", human_doing="put_Tomato_in_Bowl")
    p = result.problem
    # put_Tomato_in_Bowl <- pickup_Bowl, slice_Tomato <- pickup_Tomato, pickup_Knife <- open_Drawer
    assert set(p.done) == {"pickup_Bowl", "slice_Tomato", "pickup_Tomato", "pickup_Knife", "open_Drawer"}
    assert [(r.task, r.agent) for r in p.running] == [("put_Tomato_in_Bowl", "human")]
    assert result.schedule.has_solution and schedule_violations(p, result.schedule) == []
    assert result.runs_as_given


class _NobodyPicksTheApple(PhysicsEstimator):
    """The physics estimate with no agent able to pick up the apple."""

    def estimate(self, graph: TaskGraph, scene: Scene, team: Team) -> Estimate:
        est = super().estimate(graph, scene, team)
        tasks = tuple(t.replace(duration={}) if t.id == "pickup_Apple" else t for t in est.problem.tasks)
        return est.replace(problem=est.problem.replace(tasks=tasks))


def test_a_step_after_one_nobody_can_do_is_refused_naming_what_could_be_under_way():
    from heron.api import decompose, plan_graph

    graph = decompose("make a salad", "FloorPlan1")
    with pytest.raises(ProblemError) as info:
        plan_graph(graph, human_doing="slice_Apple", estimator=_NobodyPicksTheApple())
    msg = str(info.value)
    assert "'human' cannot be doing 'slice_Apple': it waits for pickup_Apple" in msg
    could = msg.split("could be doing: ")[1].split(", ")
    assert set(could) == {
        "open_Drawer", "pickup_Knife", "pickup_Bowl", "pickup_Tomato", "slice_Tomato",
        "put_Tomato_in_Bowl", "pickup_Lettuce", "slice_Lettuce", "put_Lettuce_in_Bowl",
    }  # fmt: skip


def test_a_step_the_human_may_not_do_is_refused():
    from heron.api import decompose, plan_graph

    graph = decompose("make a salad", "FloorPlan1")
    with pytest.raises(ProblemError, match="'human' cannot be doing 'pickup_Apple': it may not do"):
        plan_graph(graph, human_doing="pickup_Apple", estimator=_NobodyPicksTheApple())


def test_an_empty_step_name_is_refused_not_ignored(run_cli):
    code, _, err = run_cli("plan", "make a salad", "--human-doing", "")
    assert code == 2 and "non-empty" in err


def test_an_unknown_step_is_refused_naming_the_plans_steps(run_cli):
    """A step the plan lacks (no salad has a banana) is refused listing the plan's own
    sub-tasks, the near names first; it was labelled "closest" even when none was close."""
    code, _, err = run_cli("plan", "make a salad", "--human-doing", "slice_Banana")
    assert code == 2 and "'slice_Banana' is not a sub-task of the plan" in err
    assert "the plan has (any close name first): open_Drawer, pickup_Apple" in err and "(12 in all)" in err
    code, _, err = run_cli("plan", "make a salad", "--human-doing", "slice_Tomatoe")
    assert code == 2 and "(any close name first): slice_Tomato, " in err
