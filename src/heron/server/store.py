"""Durable event store: every event is appended to SQLite (WAL) before it is acknowledged."""

from __future__ import annotations

import json
import sqlite3
import threading
from pathlib import Path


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
        self._db.commit()

    def create(self, session_id: str, spec: dict, created: float) -> None:
        with self._lock:
            self._db.execute("INSERT INTO sessions VALUES (?, ?, ?)", (session_id, json.dumps(spec), created))
            self._db.commit()

    def append(self, session_id: str, event: dict) -> int:
        with self._lock:
            row = self._db.execute(
                "SELECT COALESCE(MAX(seq), -1) + 1 FROM events WHERE session = ?", (session_id,)
            ).fetchone()
            seq = int(row[0])
            self._db.execute("INSERT INTO events VALUES (?, ?, ?)", (session_id, seq, json.dumps(event)))
            self._db.commit()
            return seq

    def sessions(self) -> list[tuple[str, dict, float]]:
        with self._lock:
            rows = self._db.execute("SELECT id, spec, created FROM sessions ORDER BY created").fetchall()
        return [(i, json.loads(s), c) for i, s, c in rows]

    def events(self, session_id: str) -> list[dict]:
        with self._lock:
            rows = self._db.execute(
                "SELECT body FROM events WHERE session = ? ORDER BY seq", (session_id,)
            ).fetchall()
        return [json.loads(r[0]) for r in rows]
