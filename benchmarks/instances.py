"""Benchmark instances: the paper's four graphs and seeded random layered DAGs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from heron.problem import Problem

HERE = Path(__file__).resolve().parent
HUMAN_ONLY = ("slice_", "Heat_", "Boil_")


def paper_problems() -> dict[str, Problem]:
    """The salad (11), baking (18), chicken (16) and pasta (13) graphs, one human + one robot."""
    data = json.loads((HERE / "data" / "paper_graphs.json").read_text())
    out = {}
    for name, g in data.items():
        if name.startswith("_"):
            continue
        tasks = [
            {"id": t, "duration": {"human": d} if t.startswith(HUMAN_ONLY) else {"human": d, "robot": d}}
            for t, d in g["durations"].items()
        ]
        out[name] = Problem.model_validate(
            {
                "agents": [{"id": "human", "kind": "human"}, {"id": "robot", "kind": "robot"}],
                "tasks": tasks,
                "deps": g["deps"],
            }
        )
    return out


def random_problem(n: int, humans: int, robots: int, seed: int, incapable: float = 0.3) -> Problem:
    """A layered DAG: ~sqrt(n) layers, each task depending on 1-3 tasks of earlier layers.

    Base durations U(2, 30) s; a human takes 0.8-1.2x, a robot 1.0-2.0x; a share
    `incapable` of tasks is human-only.
    """
    rng = np.random.default_rng(seed)
    layers = max(2, round(float(np.sqrt(n))))
    layer_of = np.sort(rng.integers(0, layers, size=n))
    layer_of[0] = 0
    agents = [{"id": f"human{i + 1}", "kind": "human"} for i in range(humans)]
    agents += [{"id": f"robot{i + 1}", "kind": "robot"} for i in range(robots)]
    tasks, deps = [], []
    for i in range(n):
        base = float(rng.uniform(2.0, 30.0))
        human_only = bool(rng.random() < incapable)
        duration = {}
        for a in agents:
            if a["kind"] == "human":
                duration[a["id"]] = round(base * float(rng.uniform(0.8, 1.2)), 2)
            elif not human_only:
                duration[a["id"]] = round(base * float(rng.uniform(1.0, 2.0)), 2)
        tasks.append({"id": f"t{i:03d}", "duration": duration})
        earlier = np.flatnonzero(layer_of < layer_of[i])
        if len(earlier):
            recent = earlier[layer_of[earlier] >= layer_of[i] - 2]
            pool = recent if len(recent) else earlier
            k = min(len(pool), int(rng.integers(1, 4)))
            for p in rng.choice(pool, size=k, replace=False):
                deps.append([f"t{int(p):03d}", f"t{i:03d}"])
    return Problem.model_validate({"agents": agents, "tasks": tasks, "deps": deps})
