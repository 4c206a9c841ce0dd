"""The paper's metrics (Section 5), per trial and averaged per cell and method.

SR: share of successful trials (every sub-task of the *final* goal done by a capable
agent, never before its predecessors, every precondition held, the final state meets
the final goal, no part of the goal dropped after a decline; a method that ignores a
goal change fails). TR: sub-tasks of the final
graph done / all of them. B (Balance) as the paper's logs compute it: min / max of the
sub-tasks done by the humans and by the robots (4 and 9 give 0.444; an idle side gives
0). TS: sub-tasks executed (the paper's logs count sub-task steps). TI: realised
makespan over successful trials only ("-" if none). Extra columns: B_time, the same
ratio of busy seconds, and TS_prim, interaction primitives executed.

Estimation accuracy: the mean absolute percentage error of a method's duration
estimates against the realised durations (pauses excluded), at t = 0 (every executed
task) and after the first two observed tasks of each agent (each agent's third and
later tasks, against the estimate the method held when it started them).
Churn (beyond the paper): per re-plan, the tasks moved to or from a person plus the
pairs of their tasks whose order flipped, pooled over every re-plan of the cell; Shift:
the mean move of a person's next-task start per re-plan, seconds ("-": no re-plans).
"""

from __future__ import annotations

import math
from statistics import mean, stdev
from typing import Any

from scipy.stats import t as student_t

#: Two TIs closer than this are a tie (seconds).
TIE_SECONDS = 1e-6


def summarize(results: list[dict]) -> dict:
    """Averages of one (task, method) cell of Table 1."""
    keys: tuple[str, ...] = ("SR", "TR", "B", "TS", "TI", "SR_checklist", "B_time", "TS_prim")
    keys += ("MAPE0", "MAPE2")
    keys += ("churn", "shift")
    if not results:
        return {"n": 0, **dict.fromkeys(keys)}
    ok = [r for r in results if r["success"]]
    replans = [c for r in results for c in r.get("churn", [])]
    return {
        "n": len(results),
        "SR": mean(1.0 if r["success"] else 0.0 for r in results),
        "SR_checklist": mean(1.0 if r["checklist_complete"] else 0.0 for r in results),
        "TR": mean(r["transport_rate"] for r in results),
        "B": mean(r["balance"] for r in results),
        "TS": mean(r["total_steps"] for r in results),
        "TI": mean(r["final_makespan"] for r in ok) if ok else None,
        "B_time": _mean_of(results, "balance_time"),
        "TS_prim": _mean_of(results, "primitive_steps"),
        "MAPE0": mape(results, after=0),
        "MAPE2": mape(results, after=2),
        "churn": mean(c["moved"] + c["reordered"] for c in replans) if replans else None,
        "shift": mean(c["next_shift"] for c in replans) if replans else None,
    }


def _mean_of(results: list[dict], key: str) -> float | None:
    values = [r[key] for r in results if key in r]
    return mean(values) if values else None


def mape(results: list[dict], after: int = 0) -> float | None:
    """Pooled MAPE; `after=0`: t = 0 estimates of every task; `after=k`: each agent's (k+1)-th task on."""
    errors = []
    for r in results:
        for _agent, nth, est0, est, actual in r.get("estimates", []):
            if actual <= 0:
                continue
            if after == 0 and est0 is not None:
                errors.append(abs(est0 - actual) / actual)
            elif after > 0 and nth > after:
                errors.append(abs(est - actual) / actual)
    return mean(errors) if errors else None


def paired(ours: list[dict], theirs: list[dict]) -> dict:
    """Trial-by-trial (same seed) comparison: wins, and the mean TI difference with a 95 % CI.

    A trial counts as our win when we succeed and they fail, or both succeed and our TI
    is lower; a tie when both succeed with the same TI (within 1e-6 s); a loss otherwise.
    A trial both failed compares nothing: it is `excluded`, not a tie, and `n` counts the
    others. The difference is over trials where both succeed (Student's t interval).
    """
    pairs = min(len(ours), len(theirs))
    wins = ties = excluded = 0
    diffs = []
    for a, b in zip(ours[:pairs], theirs[:pairs], strict=True):
        if a["success"] and b["success"]:
            d = a["final_makespan"] - b["final_makespan"]
            diffs.append(d)
            wins += d < -TIE_SECONDS
            ties += abs(d) <= TIE_SECONDS
        elif a["success"] or b["success"]:
            wins += a["success"]
        else:
            excluded += 1
    n = pairs - excluded
    out: dict[str, Any] = {"n": n, "wins": wins, "ties": ties, "losses": n - wins - ties, "both": len(diffs)}
    out["excluded"] = excluded
    out |= {"diff": None, "lo": None, "hi": None}
    if diffs:
        d = mean(diffs)
        half = (
            student_t.ppf(0.975, len(diffs) - 1) * stdev(diffs) / math.sqrt(len(diffs))
            if len(diffs) > 1
            else math.inf
        )
        out.update(diff=d, lo=d - half, hi=d + half)
    return out


def below(ours: list[dict], theirs: list[dict]) -> tuple[bool, bool]:
    """Is our TI below theirs: (by the means, each over its own successful trials, as the
    paper's TI; paired, over the trials where both succeed, with our SR no lower)?

    The two differ when a method succeeds only in some trials: its mean TI is then over
    those alone (e.g. only the shorter goal-change trials), which the paired form corrects.
    A method with no successful trial is beaten by one with any, in both forms.
    """
    a, b = summarize(ours), summarize(theirs)
    if a["TI"] is None or b["TI"] is None:
        return a["TI"] is not None, a["TI"] is not None
    diff = paired(ours, theirs)["diff"]
    return a["TI"] < b["TI"], a["SR"] >= b["SR"] and diff is not None and diff < 0


def oracle_beaten(ours: list[dict], oracle: list[dict], tol: float = 1e-6) -> list[int]:
    """Trial indices where a method succeeded faster than the full-knowledge oracle (a bug)."""
    return [
        i
        for i, (a, o) in enumerate(zip(ours, oracle, strict=False))
        if a["success"] and (not o["success"] or a["final_makespan"] < o["final_makespan"] - tol)
    ]


def fmt(value: float | None, digits: int = 2) -> str:
    return "-" if value is None else f"{value:.{digits}f}"
