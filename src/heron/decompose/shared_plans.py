"""Solved planning problems shared by the processes of one server (`share_plans`).

The task planner keeps each grounded problem it solved, by a digest of the problem
(`heron.decompose.planner._PROBLEMS`), but per process: the console's worker processes
each ran the planner again for a problem another had solved (in one `bench_console` run,
13 of 27 planner runs, each 40-200 ms while a person waited for their answer). With a
store set, a process that has not solved a problem looks it up in an SQLite file the
server's processes share before it runs the planner, and adds what it solves. The key
is the digest of the whole grounded problem (actions, initial state, goal), so a plan
found there is one the planner gave for exactly that problem. The file lives in a
private temporary directory for the server's lifetime only: a plan is never carried
over to another version of the planner. Any error of the store is a miss (the planner
runs), never a failure.
"""

from __future__ import annotations

import logging
import os
import pickle
import sqlite3

from heron.tasks import TaskGraph

log = logging.getLogger(__name__)


class SharedPlans:
    """Plans by problem digest in the SQLite file `path`; one connection per process."""

    def __init__(self, path: str) -> None:
        self.path = path
        self._db: sqlite3.Connection | None = None
        self._pid = 0

    def _conn(self) -> sqlite3.Connection:
        if self._db is None or self._pid != os.getpid():  # never a connection from before a fork
            # autocommit; any thread (the planner lock serialises them); a cache: no fsync
            self._db = sqlite3.connect(self.path, timeout=1.0, isolation_level=None, check_same_thread=False)
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=OFF")
            self._db.execute("CREATE TABLE IF NOT EXISTS plans (key TEXT PRIMARY KEY, graph BLOB)")
            self._pid = os.getpid()
        return self._db

    def get(self, key: str) -> TaskGraph | None:
        try:
            row = self._conn().execute("SELECT graph FROM plans WHERE key = ?", (key,)).fetchone()
            graph = pickle.loads(row[0]) if row is not None else None  # written by this server's processes
        except (sqlite3.Error, pickle.UnpicklingError, EOFError) as exc:
            log.warning("shared plans %s: %s (planning instead)", self.path, exc)
            return None
        return graph if isinstance(graph, TaskGraph) else None

    def put(self, key: str, graph: TaskGraph) -> None:
        blob = pickle.dumps(graph, protocol=pickle.HIGHEST_PROTOCOL)
        try:
            self._conn().execute("INSERT OR IGNORE INTO plans VALUES (?, ?)", (key, blob))
        except sqlite3.Error as exc:
            log.warning("shared plans %s: %s (not shared)", self.path, exc)

    def clear(self) -> None:
        try:
            self._conn().execute("DELETE FROM plans")
        except sqlite3.Error as exc:
            log.warning("shared plans %s: %s", self.path, exc)
