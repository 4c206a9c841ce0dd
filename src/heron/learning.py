"""Learned durations: physics estimate x verb factor x agent factor, in log space.

Every observed task duration (a robot's completion, a person's finish, a xi1 progress
report, a console event) is one equation

    log(actual / physics estimate) = k[kind] + v[kind, verb] + a[agent]
                                     + s[kind] * log(estimate / pivot[kind]) + noise,

with a Gaussian prior on each kind factor (the physics model's figures for a kind, an
arm's speed or a hand's times, are off for all its manipulation verbs alike; cooking
verbs, timed by recipe tables, have none), on each verb factor (shared by every agent
of a kind: the physics model's per-verb bias beyond that), on each agent factor (this
person or robot against others of its kind) and on the noise
(`data/duration_priors.yaml`). The posterior is the exact Bayesian linear-regression
answer (a small linear solve), so one person putting things down slowly moves the
human `put_in` factor for everyone of that kind, the human kind factor (so a verb not
seen yet starts from what the others showed) and that person's own factor, by the
weights the priors give. The slope s (manipulation verbs) is how much the real time
follows the estimate: the physics estimate counts the carry from where a thing is to
where it goes, so a far put is estimated long; if the real puts take about the same
whatever the distance, s goes negative and a long estimate is trusted less, for every
verb of that kind. No agent is special-cased by id: two humans and two robots are
learned alike.

`CalibrationStore` keeps posteriors across sessions in SQLite (per agent profile and
verb), so the next session starts from what the last one learned (plus a drift: a
person is not the same every day).
"""

from __future__ import annotations

import math
import sqlite3
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from heron.agents import Team
from heron.data_tables import data_table
from heron.errors import HeronError
from heron.model import Frozen


class CalibrationError(HeronError):
    """The calibration store cannot be read or written."""


class Gaussian(Frozen):
    """A normal belief on the log scale: factor = exp(mean)."""

    mean: float = 0.0
    sd: float


class DurationLearner(Protocol):
    """What the Session needs from a duration model: a factor per agent and verb, and updates."""

    def factor(self, agent: str, verb: str, estimate: float | None = None) -> float:
        """Multiply the estimator's seconds (`estimate`, the attended part) of `verb` on `agent` by this."""
        ...

    def observe(self, key: str, agent: str, verb: str, estimate: float, actual: float) -> None:
        """One observed duration; a later observation with the same `key` replaces the earlier."""
        ...

    def posterior(self) -> dict[str, Gaussian]:
        """The current belief on every parameter that has a prior or an observation."""
        ...

    def counts(self) -> dict[str, int]:
        """Observations behind each parameter."""
        ...


def verb_param(kind: str, verb: str) -> str:
    return f"verb/{kind}/{verb}"


def agent_param(profile: str) -> str:
    return f"agent/{profile}"


def kind_param(kind: str) -> str:
    return f"kind/{kind}"


def slope_param(kind: str) -> str:
    return f"slope/{kind}"


#: The calibration store's verb column for a kind factor and a kind's slope (agent factors use '*').
ALL_VERBS, SLOPE = "**", "*slope"


@dataclass
class NullLearner:
    """No learning (the full-knowledge oracle): every factor is 1."""

    def factor(self, agent: str, verb: str, estimate: float | None = None) -> float:  # noqa: ARG002
        return 1.0

    def observe(self, key: str, agent: str, verb: str, estimate: float, actual: float) -> None:  # noqa: ARG002
        return None

    def posterior(self) -> dict[str, Gaussian]:
        return {}

    def counts(self) -> dict[str, int]:
        return {}


@dataclass
class HierarchicalLearner:
    """The log-linear model above; `priors` overrides the defaults (e.g. from a store)."""

    kinds: dict[str, str]
    profiles: dict[str, str] = field(default_factory=dict)
    priors: dict[str, Gaussian] = field(default_factory=dict)
    table: dict = field(default_factory=lambda: data_table("duration_priors.yaml"))
    _obs: dict[str, tuple[str, str, float, float]] = field(default_factory=dict)
    _post: dict[str, Gaussian] | None = None
    #: factor() answers since the last observation (a re-plan asks for every task and agent)
    _factors: dict[tuple[str, str, float | None], float] = field(default_factory=dict)

    @classmethod
    def for_team(cls, team: Team, priors: dict[str, Gaussian] | None = None) -> HierarchicalLearner:
        """One learner for every agent of `team`; profiles are the agent ids."""
        return cls(kinds={a.id: a.kind for a in team.agents}, priors=dict(priors or {}))

    def profile(self, agent: str) -> str:
        return self.profiles.get(agent, agent)

    def params(self, agent: str, verb: str) -> tuple[str, ...]:
        """The parameters whose sum is log(actual / estimate) of `verb` on `agent`."""
        kind = self.kinds[agent]
        own = verb_param(kind, verb), agent_param(self.profile(agent))
        return own if verb in self.table.get("no_kind_factor", ()) else (kind_param(kind), *own)

    def design(self, agent: str, verb: str, estimate: float | None) -> list[tuple[str, float]]:
        """The parameters of `verb` on `agent` with their weights in log(actual / estimate):
        1 for each factor; for the kind's slope, the log of `estimate` over the kind's
        pivot (how much more or less than the estimate a long or short estimate takes)."""
        row = [(n, 1.0) for n in self.params(agent, verb)]
        kind = self.kinds[agent]
        manipulation = verb not in self.table.get("no_kind_factor", ())
        if manipulation and estimate is not None and estimate > 0:
            row.append((slope_param(kind), math.log(estimate / float(self.table["slope_pivot"][kind]))))
        return row

    def kind_of(self, name: str) -> str:
        """The agent kind a parameter belongs to."""
        parts = name.split("/")
        if parts[0] in ("verb", "kind", "slope"):
            return parts[1]
        return next((k for a, k in self.kinds.items() if self.profile(a) == parts[1]), "human")

    def prior(self, name: str) -> Gaussian:
        """The stored prior of a parameter, else the data table's default."""
        if name in self.priors:
            return self.priors[name]
        parts, kind = name.split("/"), self.kind_of(name)
        if parts[0] == "verb":
            sd = self.table.get("verb_sd_by_verb", {}).get(parts[2], self.table["verb_sd"][kind])
            return Gaussian(sd=float(sd))
        if parts[0] == "kind":
            return Gaussian(sd=float(self.table["kind_sd"][kind]))
        if parts[0] == "slope":
            mean = float(self.table["slope_mean"][kind])
            return Gaussian(mean=mean, sd=float(self.table["slope_sd"][kind]))
        return Gaussian(sd=float(self.table["agent_sd"][kind]))

    def observe(self, key: str, agent: str, verb: str, estimate: float, actual: float) -> None:
        if agent not in self.kinds or estimate <= 0 or actual <= 0:
            return
        self._obs[key] = (agent, verb, estimate, math.log(actual / estimate))
        self._post = None
        self._factors.clear()

    def posterior(self) -> dict[str, Gaussian]:
        """Exact Gaussian posterior: precision = prior + X'X / noise^2 over every observation."""
        if self._post is not None:
            return self._post
        names = list(self.priors)
        rows = [(self.design(agent, verb, est), y) for agent, verb, est, y in self._obs.values()]
        for row, _ in rows:
            names += [n for n, _ in row if n not in names]
        priors = [self.prior(n) for n in names]
        noise = float(self.table["noise_sd"]) ** 2
        precision = np.diag([1.0 / p.sd**2 for p in priors])
        rhs = np.array([p.mean / p.sd**2 for p in priors])
        index = {n: i for i, n in enumerate(names)}
        for row, y in rows:
            for n, xi in row:
                rhs[index[n]] += xi * y / noise
                for m, xj in row:
                    precision[index[n], index[m]] += xi * xj / noise
        cov = np.linalg.inv(precision) if names else np.zeros((0, 0))
        mean = cov @ rhs if names else rhs
        self._post = {
            n: Gaussian(mean=float(mean[i]), sd=float(math.sqrt(cov[i, i]))) for n, i in index.items()
        }
        return self._post

    def factor(self, agent: str, verb: str, estimate: float | None = None) -> float:
        if agent not in self.kinds:
            return 1.0
        key = (agent, verb, estimate)
        if key not in self._factors:
            post = self.posterior()
            logf = sum((post.get(n) or self.prior(n)).mean * x for n, x in self.design(agent, verb, estimate))
            self._factors[key] = math.exp(logf)
        return self._factors[key]

    def counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for agent, verb, est, _ in self._obs.values():
            for n, _ in self.design(agent, verb, est):
                out[n] = out.get(n, 0) + 1
        return out


class CalibrationStore:
    """Posteriors across sessions in SQLite: one row per (profile, verb); agent rows use verb '*',
    kind factors (profile = the kind) verb '**', a kind's slope '*slope'."""

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        try:
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
            with self._connect() as db:
                db.execute(
                    "CREATE TABLE IF NOT EXISTS calibration (profile TEXT, verb TEXT, kind TEXT, mean REAL, "
                    "sd REAL, n INTEGER, sessions INTEGER, PRIMARY KEY (profile, verb))"
                )
        except (OSError, sqlite3.Error) as exc:
            raise CalibrationError(
                f"cannot open the calibration store {self.path}: {exc}; pass another --store path"
            ) from None

    def _connect(self) -> sqlite3.Connection:
        return sqlite3.connect(self.path, timeout=30)

    def rows(self) -> list[tuple[str, str, str, float, float, int, int]]:
        """(profile, verb, kind, mean, sd, observations, sessions), sorted."""
        with self._connect() as db:
            return [tuple(r) for r in db.execute("SELECT * FROM calibration ORDER BY profile, verb")]

    def priors(self) -> dict[str, Gaussian]:
        """The stored posteriors as next priors, each widened by the table's drift."""
        drift = data_table("duration_priors.yaml")["drift_sd"]
        out = {}
        for profile, verb, kind, mean, sd, _, _ in self.rows():
            if verb == "*":
                name, extra = agent_param(profile), float(drift.get(kind, 0.0))
            elif verb == ALL_VERBS:
                name, extra = kind_param(profile), float(drift.get("verb", 0.0))
            elif verb == SLOPE:
                name, extra = slope_param(profile), float(drift.get("verb", 0.0))
            else:
                name, extra = verb_param(profile, verb), float(drift.get("verb", 0.0))
            out[name] = Gaussian(mean=mean, sd=math.sqrt(sd**2 + extra**2))
        return out

    def update(self, learner: HierarchicalLearner) -> int:
        """Write back every parameter the session observed; returns how many rows changed."""
        post, counts = learner.posterior(), learner.counts()
        with self._connect() as db:
            for name, n in counts.items():
                belief = post[name]
                parts = name.split("/")
                verb = {"verb": parts[-1], "kind": ALL_VERBS, "slope": SLOPE}.get(parts[0], "*")
                profile = parts[1]
                row = db.execute(
                    "SELECT n, sessions FROM calibration WHERE profile = ? AND verb = ?", (profile, verb)
                ).fetchone()
                total, sessions = (row[0] + n, row[1] + 1) if row else (n, 1)
                db.execute(
                    "INSERT OR REPLACE INTO calibration VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (profile, verb, learner.kind_of(name), belief.mean, belief.sd, total, sessions),
                )
        return len(counts)

    def reset(self, profile: str | None = None) -> int:
        """Forget everything (or one profile); returns the rows removed."""
        with self._connect() as db:
            if profile is None:
                return db.execute("DELETE FROM calibration").rowcount
            return db.execute("DELETE FROM calibration WHERE profile = ?", (profile,)).rowcount
