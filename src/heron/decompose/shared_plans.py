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

A problem being solved is claimed first (`claim`): another process that needs the same
problem meanwhile waits for that plan instead of running the planner too. Fifty
sessions in step say the same thing at the same moment, and two planner workers each
solved the same problem at once, on two shared cores (each ~70 ms instead of ~40 ms,
the slowest answers of the console bench). A waiter solves it itself when the claim
goes (the solve failed: it gets the same error) or its process is gone, or after
`WAIT_SECONDS`.
"""

from __future__ import annotations

import logging
import os
import pickle
import sqlite3
import time

from heron.tasks import TaskGraph

log = logging.getLogger(__name__)
#: Longest wait for a problem another live process claimed before solving it here too.
WAIT_SECONDS = 30.0
#: How often a waiter looks for the plan (a planner run takes tens of milliseconds).
POLL_SECONDS = 0.005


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
            self._db.execute("CREATE TABLE IF NOT EXISTS claims (key TEXT PRIMARY KEY, pid INTEGER)")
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

    def claim(self, key: str) -> TaskGraph | None:
        """The plan for `key` if it is here, or once the process that claimed it has put it;
        None when this process is to solve it (it then holds the claim: `put` or `release`)."""
        deadline = time.monotonic() + WAIT_SECONDS
        while (graph := self.get(key)) is None:
            try:
                db = self._conn()
                if db.execute("INSERT OR IGNORE INTO claims VALUES (?, ?)", (key, os.getpid())).rowcount:
                    if (graph := self.get(key)) is not None:  # put between the look-up and the claim
                        self.release(key)
                    return graph
                row = db.execute("SELECT pid FROM claims WHERE key = ?", (key,)).fetchone()
                if row is not None and not self._waits_for(row[0], deadline):
                    db.execute("UPDATE claims SET pid = ? WHERE key = ?", (os.getpid(), key))
                    return None
            except sqlite3.Error as exc:
                log.warning("shared plans %s: %s (planning instead)", self.path, exc)
                return None
            time.sleep(POLL_SECONDS)
        return graph

    def _waits_for(self, pid: int, deadline: float) -> bool:
        """Whether to go on waiting for the claim of process `pid`: it is another process,
        alive, and the wait is not over."""
        if pid == os.getpid() or time.monotonic() > deadline:
            return False  # this process's own claim is left from a run that died with it
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True

    def put(self, key: str, graph: TaskGraph) -> None:
        """Keep the plan for `key` and let go of its claim."""
        blob = pickle.dumps(graph, protocol=pickle.HIGHEST_PROTOCOL)
        try:
            self._conn().execute("INSERT OR IGNORE INTO plans VALUES (?, ?)", (key, blob))
        except sqlite3.Error as exc:
            log.warning("shared plans %s: %s (not shared)", self.path, exc)
        self.release(key)

    def release(self, key: str) -> None:
        """Let go of the claim on `key` (its solve failed: a waiter solves it itself)."""
        try:
            self._conn().execute("DELETE FROM claims WHERE key = ?", (key,))
        except sqlite3.Error as exc:
            log.warning("shared plans %s: %s", self.path, exc)

    def clear(self) -> None:
        try:
            self._conn().execute("DELETE FROM plans")
            self._conn().execute("DELETE FROM claims")
        except sqlite3.Error as exc:
            log.warning("shared plans %s: %s", self.path, exc)
