"""Shared fixtures: the bundled FloorPlan1, a tiny synthetic corridor scene, the CLI runner;
the property tests' profile."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest
from hypothesis import settings

from heron.scene import Scene, load_scene

# Property tests draw the same examples on every run (CI must not depend on luck);
# HYPOTHESIS_PROFILE=explore draws new ones, to look for bugs.
settings.register_profile("ci", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))

# The longest tests (10-30 s each on a quiet 2-core machine) start first: with them last,
# one pytest-xdist worker ran a long test alone while the other had nothing left to do.
LONG_TESTS = (
    "test_bench.py::test_heron_beats_the_step_wise_greedy_on_every_paper_task",
    "test_bench.py::test_ray_backend_runs_the_grid_as_serial_does",
    "test_bench.py::test_killed_bench_resumes_without_redoing_trials",
    "test_console_page.py::test_a_whole_session_in_the_browser",
    "test_closed_loop.py::test_every_trial_ends_valid_and_meets_the_final_goal",
    "test_schedule_property.py::test_every_scheduler_against_the_exact_search",
    "test_decline.py::test_console_api_decline_question_and_answer",
    "test_console.py::test_killed_server_resumes_every_acknowledged_event",
    "test_console_snapshots.py::test_snapshot_plus_tail_rebuilds_the_same_session_as_every_event",
    "test_search.py::test_200_tasks_5_agents_within_5_percent_of_the_bound",
    "test_search.py::test_large_problems_beat_the_list_schedule",
)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Long tests first, the rest in their usual order (a stable sort)."""
    items.sort(key=lambda item: not item.nodeid.split("/")[-1].startswith(LONG_TESTS))


ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="session")
def fp1() -> Scene:
    return load_scene("FloorPlan1")


def corridor_scene(length_m: float = 3.0, extra: list[dict] | None = None, bend: bool = False) -> Scene:
    """A straight corridor of grid points along x (optionally turning +z at the end), two counters."""
    n = round(length_m / 0.25)
    grid = [{"x": i * 0.25, "z": 0.0} for i in range(n + 1)]
    if bend:
        grid += [{"x": length_m, "z": j * 0.25} for j in range(1, n + 1)]
    objects = [
        {
            "id": "CounterTop|+00.00|+00.90|-00.50",
            "type": "CounterTop",
            "position": {"x": 0.0, "y": 0.9, "z": -0.5},
            "receptacle": True,
        },
        {
            "id": "CounterTop|+03.00|+00.90|-00.50",
            "type": "CounterTop",
            "position": {"x": length_m, "y": 0.9, "z": -0.5},
            "receptacle": True,
        },
        *(extra or []),
    ]
    return Scene.model_validate(
        {
            "scene": "Corridor",
            "agent_start": {"x": 0.0, "y": 0.9, "z": 0.0},
            "objects": objects,
            "reachable_positions": grid,
        }
    )


@pytest.fixture
def run_cli(monkeypatch, capsys):
    """Run `heron ARGS...` in-process; return (exit code, stdout, stderr)."""
    from heron.cli import main

    def run(*args: str) -> tuple[int, str, str]:
        monkeypatch.setattr(sys, "argv", ["heron", *map(str, args)])
        code = 0
        try:
            main()
        except SystemExit as exc:
            code = int(exc.code or 0)
        captured = capsys.readouterr()
        return code, captured.out, captured.err

    return run
