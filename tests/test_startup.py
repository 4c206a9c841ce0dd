"""What a `heron` process loads: `--help` no solver, `solve` of a small file no pandas,
scipy, networkx or Session (their imports were most of the start-up; times: benchmarks/bench_startup.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import json, sys
from heron.cli import main
try:
    main(sys.argv[1:])
except SystemExit as exc:
    code = exc.code
else:
    code = 0
print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""


def loaded(*args: str) -> tuple[int, set[str], str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.run(
        [sys.executable, "-c", PROBE, *args], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    report = json.loads(proc.stderr.strip().splitlines()[-1])
    return report["code"], set(report["modules"]), proc.stdout


def test_help_loads_no_solver_no_rich_and_no_pydantic():
    code, modules, out = loaded("--help")
    assert code == 0 and "solve" in out and "Usage: heron" in out
    for heavy in ("ortools", "scipy", "numpy", "networkx", "rich", "pydantic", "yaml", "heron.session"):
        assert heavy not in modules, f"heron --help imported {heavy}"


def test_solve_of_the_salad_loads_no_pandas_scipy_networkx_or_session_and_is_optimal():
    code, modules, out = loaded("solve", "examples/salad_problem.json", "--json")
    assert code == 0
    schedule = json.loads(out)
    assert schedule["status"] == "OPTIMAL"
    assert "ortools.sat.python.cp_model" in modules
    for heavy in ("pandas", "scipy", "networkx", "yaml", "heron.session", "heron.baselines"):
        assert heavy not in modules, f"heron solve imported {heavy}"


def test_plan_of_a_salad_loads_no_unified_planning_and_so_no_scipy_stats():
    """The bundled Fast Downward is given HERON's own PDDL: unified-planning's environment
    imports its engines, ConfigSpace and scipy.stats (over a second of a cold plan)."""
    from heron.decompose import fast_downward

    if not fast_downward.available():
        pytest.skip("up-fast-downward's wheel layout differs: the unified-planning engine plans")
    code, modules, out = loaded("plan", "make a salad", "--json")
    assert code == 0 and json.loads(out)["schedule"]["status"] == "OPTIMAL"
    for heavy in ("unified_planning", "ConfigSpace", "scipy.stats"):
        assert heavy not in modules, f"heron plan imported {heavy}"


def test_cp_models_pandas_helpers_still_work_after_the_lazy_import():
    script = (
        "import sys\n"
        "from heron.schedule.ortools_cp import cp_model\n"
        "assert 'pandas' not in sys.modules\n"
        "import pandas as pd\n"
        "m = cp_model.CpModel()\n"
        "xs = m.new_int_var_series('x', pd.Index(range(3)), 0, 5)\n"
        "m.add(sum(xs) == 7)\n"
        "s = cp_model.CpSolver()\n"
        "assert s.solve(m) == cp_model.OPTIMAL\n"
        "values = s.values(xs)\n"
        "assert isinstance(values, pd.Series) and int(values.sum()) == 7\n"
        "print('ok')\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.stdout.strip() == "ok", proc.stderr


def test_a_cold_lp_call_out_of_time_returns_the_safe_bound_and_a_later_one_the_lp_value():
    # Two agents free at 0, four independent 10 s tasks: the assignment LP gives 20 s.
    # A first call with no time to import scipy returns the running tasks' end (now = 0)
    # and no assignment, without waiting for the import; the next call waits and solves.
    script = (
        "from heron.problem import Problem\n"
        "from heron.schedule.common import assignment_lp\n"
        "agents = [{'id': 'h', 'kind': 'human'}, {'id': 'r', 'kind': 'robot'}]\n"
        "p = Problem.model_validate({'agents': agents,\n"
        "    'tasks': [{'id': f't{i}', 'duration': {'h': 10, 'r': 10}} for i in range(4)]})\n"
        "cold = assignment_lp(p, seconds=1e-6)\n"
        "warm = assignment_lp(p, seconds=None)\n"
        "print(cold[0], len(cold[1]), round(warm[0], 6), sum(warm[1].values()))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.run(
        [sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.stdout.split() == ["0.0", "0", "20.0", "4.0"], proc.stderr


def test_solve_prints_plain_lines_without_rich_or_click_and_ids_as_given(tmp_path):
    # rich turned ':smile:' in an id into an emoji; plain lines need neither rich nor click.
    problem = tmp_path / "p.json"
    problem.write_text(
        json.dumps(
            {
                "agents": [{"id": "human", "kind": "human"}],
                "tasks": [{"id": "say:smile:", "duration": {"human": 2}}],
            }
        )
    )
    code, modules, out = loaded("solve", str(problem))
    assert code == 0
    assert out.splitlines()[-1] == "- say:smile: | human | 0.00 → 2.00"
    for heavy in ("rich", "click"):
        assert heavy not in modules, f"heron solve imported {heavy}"
