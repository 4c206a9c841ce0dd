"""Fast Downward without its driver: the translator in this process, the search binary once.

`up-fast-downward`'s engine runs the planner's Python driver, which starts a second
Python for the translator and then the search binary: two interpreter start-ups and
the translator's imports (about 0.25 s of CPU) for a problem that translates in 35 ms
and is searched in 30 ms. Here the problem is written by unified-planning's PDDL
writer, translated by Fast Downward's own translator (imported once from the wheel),
and searched by the wheel's `downward` binary with the same `lama-first` configuration
the driver's alias names. Same translator, same search: the same plans, about 4x less
CPU per plan. When the wheel's layout is not the one expected, `available()` is False
and the planner falls back to the unified-planning engine.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
import tempfile
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from heron.decompose.strips import Task

# Fast Downward's exit codes (driver/returncodes.py) that mean "no plan exists".
_UNSOLVABLE = {10, 11, 12}
_SEARCH_TIMEOUT_S = 300.0


@cache
def _downward_dir() -> Path | None:
    spec = importlib.util.find_spec("up_fast_downward")
    if spec is None or spec.origin is None:
        return None
    return Path(spec.origin).parent / "downward"


@cache
def available() -> bool:
    """Whether the wheel has the translator package, the search binary and the alias table."""
    root = _downward_dir()
    if root is None:
        return False
    return all(
        p.exists()
        for p in (_bin_dir() / "downward", _bin_dir() / "fast_downward" / "translate", root / "driver")
    )


def _bin_dir() -> Path:
    root = _downward_dir()
    assert root is not None, "call available() first"
    return root / "builds" / "release" / "bin"


def _quiet(*args: Any, **kwargs: Any) -> None:
    """The translator's `print`: its progress lines to stdout (the caller's) dropped, files written."""
    file = kwargs.get("file")
    if file is not None and file is not sys.stdout:
        print(*args, **kwargs)


@cache
def _translator() -> tuple[Any, Any, Any, Any]:
    """Fast Downward's translator modules, imported once, printing nothing."""
    bin_dir = str(_bin_dir())
    if bin_dir not in sys.path:
        sys.path.append(bin_dir)
    from fast_downward.translate import normalize, options, pddl_parser
    from fast_downward.translate.main import pddl_to_sas

    for name, module in list(sys.modules.items()):
        if name.startswith("fast_downward.translate") and isinstance(module, ModuleType):
            module.print = _quiet  # type: ignore[attr-defined]
    return options, pddl_parser, normalize, pddl_to_sas


@cache
def _lama_first() -> list[str]:
    """The search options the driver's `--alias lama-first` stands for, read from its alias table."""
    root = _downward_dir()
    assert root is not None
    package = "_heron_fd_driver"  # the driver's package under a name of its own ("driver" is common)
    if package not in sys.modules:
        spec = importlib.util.spec_from_file_location(
            package, root / "driver" / "__init__.py", submodule_search_locations=[str(root / "driver")]
        )
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[package] = module
        spec.loader.exec_module(module)
    aliases = importlib.import_module(f"{package}.aliases")
    return list(aliases.ALIASES["lama-first"])


def translate(domain: Path, problem: Path, sas: Path) -> None:
    """Fast Downward's translation of the PDDL files `domain` and `problem`, written to `sas`.

    Not thread-safe (the translator keeps its options in a module global): the caller
    holds the planner lock.
    """
    options, pddl_parser, normalize, pddl_to_sas = _translator()
    options.set_options([str(domain), str(problem), "--sas-file", str(sas)])
    task = pddl_parser.open(domain_filename=str(domain), problem_filename=str(problem))
    normalize.normalize(task)
    with sas.open("w") as f:
        pddl_to_sas(task).output(f)


def plan(task: Task) -> tuple[list[str] | None, str]:
    """The PDDL names of the actions of a plan for `task` (None if none exists), and a
    status word. Not thread-safe (`translate`): the caller holds the planner lock."""
    with tempfile.TemporaryDirectory(prefix="heron-fd-") as tmp:
        names = ("domain.pddl", "problem.pddl", "output.sas", "plan")
        domain, prob, sas, out = (Path(tmp) / n for n in names)
        domain.write_text(task.domain())
        prob.write_text(task.problem())
        translate(domain, prob, sas)
        binary = _bin_dir() / "downward"
        with sas.open() as stdin:
            done = subprocess.run(
                [str(binary), *_lama_first(), "--internal-plan-file", str(out)],
                stdin=stdin,
                capture_output=True,
                text=True,
                timeout=_SEARCH_TIMEOUT_S,
                check=False,
            )
        if done.returncode in _UNSOLVABLE:
            return None, "unsolvable"
        if done.returncode != 0 or not out.exists():
            tail = (done.stderr + done.stdout).strip().splitlines()[-3:] or ["no output"]
            return None, f"exit code {done.returncode}: {' / '.join(tail)}"
        steps = [line.strip("() \n").split()[0] for line in out.read_text().splitlines() if line[:1] == "("]
    return steps, "solved"
