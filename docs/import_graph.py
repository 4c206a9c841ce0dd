"""Draw HERON's import graph and check its layering (run: python docs/import_graph.py).

Reads every module under src/heron with `ast` (module-level imports and the lazy
imports inside functions alike; `if TYPE_CHECKING:` blocks are skipped) and writes
docs/import-graph.dot (Graphviz) and docs/import-graph.md (the layers and every edge).
`violations()` lists imports from a lower layer into a higher one; tests/test_layers.py
fails on any, and on a concrete decomposer, estimator or scheduler imported by the Session.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

#: Layers from the bottom: a module may import its own layer and the ones below.
LAYERS: dict[str, tuple[str, ...]] = {
    "0 base": ("errors", "limits", "model", "io", "registry", "data_tables", "data", "dag"),
    "1 data model": ("agents", "scene", "tasks", "problem", "events", "metrics", "human"),
    "2 world": ("world", "grounding", "standins", "decline"),
    "3 roles": ("decompose", "estimate", "schedule", "executors", "llm", "learning"),
    "4 session": ("session", "eventlog", "trace", "checks"),
    "5 drivers": ("simulate", "baselines", "report", "viz"),
    "6 interfaces": ("api", "replay", "experiment", "server", "cli", "__init__"),
}

#: Upward imports allowed, each with its reason (listed in docs/design-notes.md).
EXCEPTIONS: dict[tuple[str, str], str] = {
    ("heron.executors.ai2thor", "heron.api"): "takes a scene name as the CLI does; `api.resolve_scene` "
    "(stand-ins, benchmark scenes) is imported lazily when the executor is built",
}

#: Concrete role implementations the Session must not import (it knows their Protocols).
CONCRETE = (
    "heron.decompose.recipes",
    "heron.decompose.llm",
    "heron.estimate.physics",
    "heron.estimate.reference",
    "heron.estimate.llm",
    "heron.schedule.cpsat",
    "heron.schedule.milp",
    "heron.schedule.greedy",
    "heron.schedule.baselines",
    "heron.schedule.search",
    "heron.executors.simulated",
    "heron.executors.ai2thor",
)


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> int:
    first = module.split(".")[1] if "." in module else "__init__"
    for i, names in enumerate(LAYERS.values()):
        if first in names:
            return i
    raise KeyError(f"{module} has no layer: add it to LAYERS in docs/import_graph.py")


def _imports(tree: ast.AST, module: str) -> set[str]:
    found: set[str] = set()
    package = module if module.count(".") == 0 else module.rsplit(".", 1)[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            node.body = []  # typing-only imports are no dependency at run time
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("heron")}
        elif isinstance(node, ast.ImportFrom) and node.module:
            base = node.module if node.level == 0 else f"{package}.{node.module}"
            if base.startswith("heron"):
                found.add(base)
    return found


def graph() -> dict[str, set[str]]:
    """Module -> the heron modules it imports (self-imports dropped)."""
    out = {}
    for path in sorted((SRC / "heron").rglob("*.py")):
        name = module_name(path)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        out[name] = {m for m in _imports(tree, name) if m != name}
    return out


def violations(edges: dict[str, set[str]] | None = None) -> list[str]:
    """Imports that go up a layer, and concrete implementations imported by the Session."""
    edges = edges if edges is not None else graph()
    bad = [
        f"{a} (layer {layer_of(a)}) imports {b} (layer {layer_of(b)})"
        for a, targets in edges.items()
        for b in sorted(targets)
        if layer_of(b) > layer_of(a) and (a, b) not in EXCEPTIONS
    ]
    session = sorted(edges["heron.session"])
    bad += [f"heron.session imports the concrete {b}" for b in session if b in CONCRETE]
    return bad


def write(edges: dict[str, set[str]]) -> None:
    names = list(LAYERS)
    dot = ["digraph heron {", "  rankdir=BT; node [shape=box, fontsize=10];"]
    for i, label in enumerate(names):
        members = sorted(m for m in edges if layer_of(m) == i)
        nodes = " ".join(f'"{m}";' for m in members)
        dot.append(f'  subgraph cluster_{i} {{ label="{label}"; {nodes} }}')
    dot += [f'  "{a}" -> "{b}";' for a in sorted(edges) for b in sorted(edges[a])]
    dot.append("}")
    (ROOT / "docs" / "import-graph.dot").write_text("\n".join(dot) + "\n", encoding="utf-8")
    md = [
        "# Import graph",
        "",
        "Drawn by `python docs/import_graph.py` from the source (`ast`); Graphviz: `docs/import-graph.dot`.",
        "A module imports only its own layer and the layers below (checked by `tests/test_layers.py`).",
        "",
    ]
    for i, label in enumerate(names):
        md += [f"## Layer {label}", ""]
        for m in sorted(x for x in edges if layer_of(x) == i):
            deps = ", ".join(sorted(d.removeprefix("heron.") for d in edges[m])) or "—"
            md.append(f"- `{m}` → {deps}")
        md.append("")
    (ROOT / "docs" / "import-graph.md").write_text("\n".join(md), encoding="utf-8")


if __name__ == "__main__":
    g = graph()
    write(g)
    problems = violations(g)
    print("\n".join(problems) or "no layering violations", file=sys.stderr)
    sys.exit(1 if problems else 0)
