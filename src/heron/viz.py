"""Gantt charts of schedules: one lane per agent, travel drawn before each task.

A task with an unattended part (a pot boiling: `ProblemTask.unattended`) is drawn as
its attended start in the lane's colour and the process after it as a thin hatched bar
under the lane, so work the agent does in parallel with the process shows above it.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from heron.io import atomic_target
from heron.problem import Entry, Schedule

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

_COLOURS = {"human": "#4C72B0", "robot": "#DD8452"}


def draw_gantt(
    schedule: Schedule,
    ax: Axes | None = None,
    kinds: dict[str, str] | None = None,
    title: str | None = None,
    marks: list[tuple[float, str]] | None = None,
    unattended: dict[str, float] | None = None,
    called_off: tuple[Entry, ...] = (),
) -> Figure:
    """Draw `schedule` on `ax` (a new figure if None) and return the figure; `marks` are
    labelled times (marks at one instant share one line and one label); `called_off` are
    tasks stopped part-way (a goal change no longer needed them), drawn where they ran."""
    lanes = sorted({e.agent for e in (*schedule.entries, *called_off)})
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(12, max(2.0, 0.9 * len(lanes) + 1.2)))
    kinds = kinds or {}
    for row, agent in enumerate(lanes):
        colour = _COLOURS.get(kinds.get(agent, ""), "#55A868")
        for e in (e for e in schedule.entries if e.agent == agent):
            _draw_entry(ax, row, e, colour, (unattended or {}).get(e.task, 0.0))
        for e in (e for e in called_off if e.agent == agent):
            _draw_called_off(ax, row, e, colour)
    for t, label in _merged_marks(marks or []):
        ax.axvline(t, color="crimson", linestyle="--", linewidth=1)
        ax.text(
            t, 0.98, label, color="crimson", fontsize=7, rotation=90, va="top", ha="right",
            transform=ax.get_xaxis_transform(),
        )  # fmt: skip
    ax.set_yticks(range(len(lanes)), lanes)
    ax.set_xlabel("time (s)")
    ax.invert_yaxis()
    span = schedule.makespan or 0.0
    ax.set_title(title or f"{schedule.solver}: {schedule.status}, makespan {span:.2f} s")
    ax.grid(axis="x", alpha=0.3)
    figure: Figure = ax.figure  # type: ignore[assignment]
    return figure


#: Marks closer than this (s) are one instant: their labels would be drawn on one another.
SAME_INSTANT = 1e-6


def _merged_marks(marks: list[tuple[float, str]]) -> list[tuple[float, str]]:
    """Marks at one instant as one mark whose label joins theirs ("re-plan 1: performance;
    re-plan 2: goal_change"), in time order."""
    merged: list[tuple[float, list[str]]] = []
    for t, label in sorted(marks, key=lambda m: m[0]):
        if merged and t - merged[-1][0] <= SAME_INSTANT:
            merged[-1][1].append(label)
        else:
            merged.append((t, [label]))
    return [(t, "; ".join(labels)) for t, labels in merged]


def gantt(
    schedule: Schedule,
    path: str | Path,
    kinds: dict[str, str] | None = None,
    title: str | None = None,
    marks: list[tuple[float, str]] | None = None,
    unattended: dict[str, float] | None = None,
    called_off: tuple[Entry, ...] = (),
) -> Path:
    """Draw `schedule` to a PNG/SVG/PDF file (by extension); returns the path written.
    `unattended` gives the seconds at the end of a task that run on their own."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = draw_gantt(
        schedule, kinds=kinds, title=title, marks=marks, unattended=unattended, called_off=called_off
    )
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with atomic_target(out) as tmp:
            fig.savefig(tmp, dpi=130, format=out.suffix.lstrip(".").lower() or "png")
    finally:
        plt.close(fig)
    return out


def _draw_entry(ax: Any, row: int, e: Entry, colour: str, unattended: float) -> None:
    """One task: travel, the agent's own part, and an unattended process under the lane."""
    if e.travel > 0:
        ax.barh(
            row, e.travel, left=e.start - e.travel, height=0.25, color=colour, alpha=0.35, hatch="//",
            edgecolor="none",
        )  # fmt: skip
    process = min(max(unattended, 0.0), e.end - e.start)
    own = e.end - e.start - process
    ax.barh(row, max(own, 1e-3), left=e.start, height=0.6, color=colour, edgecolor="black", linewidth=0.6)
    if process > 0:
        ax.barh(
            row + 0.38, process, left=e.start + own, height=0.14, color="white", edgecolor=colour,
            hatch="xx", linewidth=0.6,
        )  # fmt: skip
        ax.text(
            e.start + own + process / 2, row + 0.38, f"{e.task} (unattended)", ha="center", va="center",
            fontsize=6, clip_on=True,
        )  # fmt: skip
    label_width = own if process > 0 else e.end - e.start
    ax.text(
        e.start + label_width / 2,
        row,
        e.task,
        ha="center",
        va="center",
        fontsize=7,
        rotation=0 if label_width > 12 else 90,
        clip_on=True,
    )


def _draw_called_off(ax: Any, row: int, e: Entry, colour: str) -> None:
    """A task called off part-way: a hatched, faded bar over the time it ran, labelled so."""
    if e.travel > 0:
        ax.barh(
            row, e.travel, left=e.start - e.travel, height=0.25, color=colour, alpha=0.2, hatch="//",
            edgecolor="none",
        )  # fmt: skip
    width = max(e.end - e.start, 1e-3)
    ax.barh(
        row, width, left=e.start, height=0.6, color=colour, alpha=0.35, hatch="\\\\", edgecolor="crimson",
        linewidth=0.8, linestyle="--",
    )  # fmt: skip
    ax.text(
        e.start + width / 2, row, f"{e.task} (called off)", ha="center", va="center", fontsize=7,
        rotation=0 if width > 12 else 90, clip_on=True,
    )  # fmt: skip
