"""Durable event store: every event is in SQLite (WAL, fsync) before it is acknowledged.

Writes go through one writer thread that commits whatever has queued up in one
transaction (group commit), so the event loop never waits on a disk flush and fifty
sessions cost one fsync per batch, not one per event. `submit` queues an event and
returns a future that is done once the event is on disk; the console awaits it before
it applies or acknowledges the event. Events are written in the order they were
submitted, so the log on disk is always a prefix of what the sessions applied: a crash
loses at most events nobody was told about, never one before an acknowledged one. After
a failed write the store refuses every later event (a gap would replay differently).

Besides sessions and events, the `lifecycle` table records when a session was first
seen finished and when it was archived; archived sessions keep their events but are
not rebuilt at start-up (`sessions()` leaves them out). `snapshots` holds the latest
snapshot of each session (`heron.server.snapshots`), written through the same queue,
so it is on disk only after every event it covers. Snapshots are signed with a key in
a file next to the database (`<db>.key`, mode 0600): a snapshot altered in the
database alone fails its signature and is never loaded.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import logging
import os
import queue
import secrets
import sqlite3
import threading
from concurrent.futures import Future
from pathlib import Path

from heron.errors import HeronError

log = logging.getLogger(__name__)
#: Most events committed in one transaction.
BATCH = 1000


class StoreError(HeronError):
    """The event store could not write (disk full, file removed): no event is acknowledged."""


#: One write: SQL, its parameters, and the future told when it is on disk (with `result`).
_Item = tuple[str, tuple, "Future[int]", int]
_INSERT_EVENT = "INSERT INTO events VALUES (?, ?, ?)"


class EventStore:
    """Sessions and their events; a restart rebuilds sessions by replaying their events."""

    def __init__(self, path: str | Path) -> None:
        self.path = str(path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, timeout=30)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=FULL")
        self._db.execute("CREATE TABLE IF NOT EXISTS sessions (id TEXT PRIMARY KEY, spec TEXT, created REAL)")
        self._db.execute(
            "CREATE TABLE IF NOT EXISTS events (session TEXT, seq INTEGER, body TEXT, "
            "PRIMARY KEY (session, seq))"
        )
        self._db.execute(
            "CREATE TABLE IF NOT EXISTS lifecycle (session TEXT PRIMARY KEY, finished REAL, archived REAL)"
        )
        self._db.execute(
            "CREATE TABLE IF NOT EXISTS snapshots "
            "(session TEXT PRIMARY KEY, seq INTEGER, blob BLOB, mac BLOB)"
        )
        self._db.commit()
        self._key = _key_file(Path(self.path + ".key"))
        self._queue: queue.SimpleQueue[_Item | None] = queue.SimpleQueue()
        self._submit_lock = threading.Lock()
        self._next: dict[str, int] = {}
        self._last: Future[int] | None = None
        self._failed: str | None = None
        self._writer: threading.Thread | None = None

    # ------------------------------------------------------------ events
    def submit(self, session_id: str, event: dict) -> Future[int]:
        """Queue `event` for writing; the future's result is its sequence number, once on disk."""
        body = json.dumps(event)
        with self._submit_lock:
            if session_id not in self._next:
                self._next[session_id] = self.count(session_id)
            seq = self._next[session_id]
            self._next[session_id] = seq + 1
            return self._enqueue(_INSERT_EVENT, (session_id, seq, body), seq)

    def save_snapshot(self, session_id: str, seq: int, blob: bytes) -> Future[int]:
        """Keep `blob` as the session's state after its first `seq` events (replacing the older one);
        written after every event submitted before it."""
        mac = self._mac(session_id, seq, blob)
        with self._submit_lock:
            sql = "INSERT OR REPLACE INTO snapshots VALUES (?, ?, ?, ?)"
            return self._enqueue(sql, (session_id, seq, blob, mac), seq)

    def load_snapshot(self, session_id: str) -> tuple[int, bytes] | None:
        """The latest snapshot (seq, blob) whose signature holds and whose events are all on disk."""
        self.flush()
        with self._lock:
            row = self._db.execute(
                "SELECT seq, CAST(blob AS BLOB), CAST(mac AS BLOB) FROM snapshots WHERE session = ?",
                (session_id,),
            ).fetchone()
        if row is None:
            return None
        seq, blob, mac = int(row[0]), bytes(row[1]), bytes(row[2])
        if not hmac.compare_digest(mac, self._mac(session_id, seq, blob)) or self.count(session_id) < seq:
            return None
        return seq, blob

    def _mac(self, session_id: str, seq: int, blob: bytes) -> bytes:
        return hmac.new(self._key, f"{session_id}|{seq}|".encode() + blob, hashlib.sha256).digest()

    def _enqueue(self, sql: str, params: tuple, result: int) -> Future[int]:
        """(Holding the submit lock.) Queue one write; the writer thread starts on first use."""
        if self._failed is not None:
            raise StoreError(f"the event store {self.path} could not write: {self._failed}")
        done: Future[int] = Future()
        done.set_running_or_notify_cancel()  # a caller that stops waiting cannot unwrite it
        self._last = done
        if self._writer is None:
            self._writer = threading.Thread(target=self._write_loop, name="heron-store", daemon=True)
            self._writer.start()
        self._queue.put((sql, params, done, result))
        return done

    def append(self, session_id: str, event: dict) -> int:
        """Write `event` and wait until it is on disk; its sequence number."""
        return self.submit(session_id, event).result()

    def flush(self) -> None:
        """Wait until every event submitted so far is on disk (or failed)."""
        last = self._last
        if last is not None:
            last.exception()

    def close(self) -> None:
        """Write what is queued, then stop the writer thread."""
        with self._submit_lock:
            writer, self._writer = self._writer, None
        if writer is not None:
            self._queue.put(None)
            writer.join()

    def _write_loop(self) -> None:
        while True:
            first = self._queue.get()
            if first is None:
                return
            batch = [first]
            while len(batch) < BATCH:
                try:
                    item = self._queue.get_nowait()
                except queue.Empty:
                    break
                if item is None:
                    self._queue.put(None)  # stop after this batch
                    break
                batch.append(item)
            self._write(batch)

    def _write(self, batch: list[_Item]) -> None:
        try:
            if self._failed is not None:
                raise StoreError(self._failed)
            with self._lock:
                for sql, rows in _runs(batch):  # few calls: each one hands the GIL back and forth
                    self._db.executemany(sql, rows)
                self._db.commit()
        except Exception as exc:  # nothing after a lost event may be written or acknowledged
            with self._lock:
                self._db.rollback()
            self._failed = self._failed or f"{type(exc).__name__}: {exc}"
            log.error("event store %s: %s", self.path, self._failed)
            for _, _, done, _ in batch:
                done.set_exception(StoreError(f"the event store {self.path} could not write: {self._failed}"))
            return
        for _, _, done, result in batch:
            done.set_result(result)

    def count(self, session_id: str) -> int:
        """How many events of the session are on disk."""
        with self._lock:
            row = self._db.execute("SELECT COUNT(*) FROM events WHERE session = ?", (session_id,)).fetchone()
        return int(row[0])

    def events(self, session_id: str, start: int = 0) -> list[dict]:
        """The session's events from number `start` on (0: all), in order (after pending writes)."""
        self.flush()
        with self._lock:
            rows = self._db.execute(
                "SELECT body FROM events WHERE session = ? AND seq >= ? ORDER BY seq", (session_id, start)
            ).fetchall()
        return [json.loads(r[0]) for r in rows]

    # ------------------------------------------------------------ sessions
    def mark_finished(self, session_id: str, when: float) -> float:
        """Record that the session is finished (first time only); returns when it first was."""
        with self._lock:
            self._db.execute(
                "INSERT OR IGNORE INTO lifecycle (session, finished) VALUES (?, ?)", (session_id, when)
            )
            self._db.commit()
            row = self._db.execute(
                "SELECT finished FROM lifecycle WHERE session = ?", (session_id,)
            ).fetchone()
        return float(row[0])

    def finished_at(self, session_id: str) -> float | None:
        with self._lock:
            row = self._db.execute(
                "SELECT finished FROM lifecycle WHERE session = ?", (session_id,)
            ).fetchone()
        return None if row is None else float(row[0])

    def archive(self, session_id: str, when: float) -> None:
        with self._lock:
            self._db.execute("UPDATE lifecycle SET archived = ? WHERE session = ?", (when, session_id))
            self._db.commit()

    def is_archived(self, session_id: str) -> bool:
        with self._lock:
            row = self._db.execute(
                "SELECT 1 FROM lifecycle WHERE session = ? AND archived IS NOT NULL", (session_id,)
            ).fetchone()
        return row is not None

    def create(self, session_id: str, spec: dict, created: float) -> None:
        """Record a new session. It has no events yet, so its first `submit` counts none: a
        COUNT there runs on the caller's thread (the console's event loop) under the lock the
        writer holds through each commit, and stalled every request while it waited."""
        with self._lock:
            self._db.execute("INSERT INTO sessions VALUES (?, ?, ?)", (session_id, json.dumps(spec), created))
            self._db.commit()
        with self._submit_lock:
            self._next.setdefault(session_id, 0)

    def sessions(self) -> list[tuple[str, dict, float]]:
        with self._lock:
            rows = self._db.execute(
                "SELECT id, spec, created FROM sessions WHERE id NOT IN "
                "(SELECT session FROM lifecycle WHERE archived IS NOT NULL) ORDER BY created"
            ).fetchall()
        return [(i, json.loads(s), c) for i, s, c in rows]


def _key_file(path: Path) -> bytes:
    """The snapshot-signing key next to the database, created (mode 0600) on first use."""
    try:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    except FileExistsError:
        return path.read_bytes()
    with os.fdopen(fd, "wb") as fh:
        fh.write(secrets.token_bytes(32))
    return path.read_bytes()


def _runs(batch: list[_Item]) -> list[tuple[str, list[tuple]]]:
    """The batch's writes as runs of the same statement, in order (one `executemany` each)."""
    runs: list[tuple[str, list[tuple]]] = []
    for sql, params, _, _ in batch:
        if runs and runs[-1][0] == sql:
            runs[-1][1].append(params)
        else:
            runs.append((sql, [params]))
    return runs
