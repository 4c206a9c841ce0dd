"""The paper's metrics (Section 5), per trial and averaged per task and method.

SR: share of successful trials (every final sub-task done by a capable agent, never
before its predecessors, every precondition held, the final state meets the goal).
TR: sub-tasks of the final graph done / all of them. Balance: min(T_H, T_R) /
max(T_H, T_R) of busy time (an idle side gives 0; both idle gives 0). TS: primitive
actions executed. TI: realised makespan, over successful trials only ("-" if none).
Beside SR, the checklist view (every sub-task done) is reported; the two can differ.
"""

from __future__ import annotations

from statistics import mean


def summarize(results: list[dict]) -> dict:
    """Averages of one (task, method) cell of Table 1."""
    if not results:
        return {"n": 0, "SR": None, "TR": None, "B": None, "TS": None, "TI": None, "SR_checklist": None}
    ok = [r for r in results if r["success"]]
    return {
        "n": len(results),
        "SR": mean(1.0 if r["success"] else 0.0 for r in results),
        "SR_checklist": mean(1.0 if r["checklist_complete"] else 0.0 for r in results),
        "TR": mean(r["transport_rate"] for r in results),
        "B": mean(r["balance"] for r in results),
        "TS": mean(r["total_steps"] for r in results),
        "TI": mean(r["final_makespan"] for r in ok) if ok else None,
    }


def fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"
