"""Plots draw on a caller's matplotlib axes and return the figure, so they are checked by content."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt

from heron.problem import Entry, Schedule
from heron.viz import draw_gantt


def test_gantt_draws_each_task_and_its_travel_on_the_given_axes():
    schedule = Schedule(
        status="OPTIMAL",
        makespan=9.0,
        solver="cpsat",
        entries=(
            Entry(task="pickup_Tomato", agent="robot", start=3.0, end=9.0, travel=3.0),
            Entry(task="slice_Lettuce", agent="human", start=0.0, end=5.0),
        ),
    )
    fig, ax = plt.subplots()
    assert (
        draw_gantt(schedule, ax=ax, kinds={"robot": "robot", "human": "human"}, marks=[(4.0, "re-plan")])
        is fig
    )
    bars = sorted((round(p.get_x(), 3), round(p.get_width(), 3)) for p in ax.patches)
    assert bars == [(0.0, 3.0), (0.0, 5.0), (3.0, 6.0)]  # travel 0-3, the human's task, the robot's
    labels = {t.get_text() for t in ax.texts}
    assert {"pickup_Tomato", "slice_Lettuce", "re-plan"} <= labels
    assert [t.get_text() for t in ax.get_yticklabels()] == ["human", "robot"]
    assert ax.get_title() == "cpsat: OPTIMAL, makespan 9.00 s"
    plt.close(fig)


def test_executed_gantt_draws_a_called_off_task_and_one_label_per_instant():
    """The robot's pickup_Apple ran 3.73-8.61 s and was called off: drawn there, marked so;
    two re-plans at 8.61 s share one line and one label, the one at 17.77 s has its own."""
    schedule = Schedule(
        status="FEASIBLE",
        makespan=20.0,
        solver="executed",
        entries=(Entry(task="pickup_Lettuce", agent="robot", start=8.61, end=17.77),),
    )
    off = (Entry(task="pickup_Apple", agent="robot", start=3.73, end=8.61, travel=1.5),)
    marks = [(8.61, "re-plan 1: performance"), (8.61, "re-plan 2: goal_change"), (17.77, "re-plan 3: x")]
    fig, ax = plt.subplots()
    draw_gantt(schedule, ax=ax, marks=marks, called_off=off)
    bars = sorted((round(p.get_x(), 3), round(p.get_width(), 3)) for p in ax.patches)
    assert bars == [(2.23, 1.5), (3.73, 4.88), (8.61, 9.16)]  # travel, the called-off part, the pickup
    labels = [t.get_text() for t in ax.texts]
    assert "pickup_Apple (called off)" in labels
    assert [lb for lb in labels if lb.startswith("re-plan")] == [
        "re-plan 1: performance; re-plan 2: goal_change",
        "re-plan 3: x",
    ]
    assert len(ax.lines) == 2
    plt.close(fig)


def test_simulate_gantt_is_given_the_called_off_task(run_cli, tmp_path, monkeypatch):
    """`heron simulate "make a salad" --seed 3 --mode goal_change`: the robot's pickup_Apple
    is called off at the goal change; the executed Gantt gets it (it was left out)."""
    import heron.viz

    seen: dict = {}

    def record(_schedule, path, **kw):
        seen.update(kw)
        return path

    monkeypatch.setattr(heron.viz, "gantt", record)
    code, _, err = run_cli(
        "simulate", "make a salad", "--seed", "3", "--mode", "goal_change", "--gantt", tmp_path / "x.png"
    )
    assert code == 0, err
    assert [(e.agent, e.task) for e in seen["called_off"]] == [("robot", "pickup_Apple")]
    e = seen["called_off"][0]
    assert round(e.start, 2) == 3.73 and round(e.end, 2) == 8.61
