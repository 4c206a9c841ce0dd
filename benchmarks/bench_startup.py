"""Start-up benchmark: wall time of whole `heron` processes (min / median / max of N runs).

Run: `.venv/bin/python benchmarks/bench_startup.py [--runs 7]`. Wall time and the user +
sys CPU time of each process (the latter depends far less on the load). Beside HERON's commands it
times a bare interpreter and an interpreter that only imports typer, rich and pydantic
(what any typer CLI of this kind pays) and one that imports what `heron solve` cannot do
without (typer's pydantic adapters, numpy, OR-Tools' cp_model; networkx no longer), measured in
the same run, so a loaded machine shows as such. Targets (issue 17): `heron --help` <= 0.3 s, `heron solve
examples/salad_problem.json` <= 0.6 s.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

from rich.console import Console
from rich.table import Table

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
SALAD = "examples/salad_problem.json"
COMMANDS = {
    "python -c pass (interpreter alone)": [PY, "-c", "pass"],
    "import typer, rich, pydantic (CLI floor)": [PY, "-c", "import typer, rich.console, pydantic"],
    "import typer, pydantic, numpy, cp_model (solve floor)": [
        PY,
        "-c",
        "import typer, typer._adapters, pydantic, numpy\n"
        "from heron.schedule.ortools_cp import cp_model",
    ],
    "heron --help": [PY, "-m", "heron.cli", "--help"],
    "heron solve examples/salad_problem.json": [PY, "-m", "heron.cli", "solve", SALAD],
    'heron plan "make a salad"': [PY, "-m", "heron.cli", "plan", "make a salad"],
}
TARGETS = {"heron --help": 0.3, "heron solve examples/salad_problem.json": 0.6}


def timed(cmd: list[str]) -> tuple[float, float]:
    """(wall seconds, user + sys CPU seconds) of one run of `cmd`; the CPU time depends
    much less on how loaded the machine is than the wall time."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seconds = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return seconds, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--runs", type=int, default=7)
    args = parser.parse_args()
    table = Table(title=f"Whole processes, {args.runs} runs each (s): wall time and user + sys CPU time")
    for col in ("command", "wall min", "median", "max", "CPU min", "median", "max", "target (wall)"):
        table.add_column(col, justify="left" if col == "command" else "right")
    load = os.getloadavg()[0]
    for label, cmd in COMMANDS.items():
        timed(cmd)  # warm the file cache
        runs = [timed(cmd) for _ in range(args.runs)]
        target = TARGETS.get(label)
        cells = []
        for values in ([w for w, _ in runs], [c for _, c in runs]):
            cells += [f"{min(values):.3f}", f"{statistics.median(values):.3f}", f"{max(values):.3f}"]
        table.add_row(label, *cells, f"<= {target}" if target else "")
    Console(width=140).print(table)
    end = os.getloadavg()[0]
    print(f"load average at the start: {load:.1f}, at the end: {end:.1f} on {os.cpu_count()} cores")


if __name__ == "__main__":
    main()
