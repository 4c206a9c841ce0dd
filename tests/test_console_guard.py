"""The console's front door and store, in-process: scenes, bodies, tokens, hosts, broken and idle sessions."""

from __future__ import annotations

import asyncio
import builtins
import json
import os
import sqlite3
import time
from pathlib import Path

import pytest

pytest.importorskip("fastapi")

from fastapi.testclient import TestClient

from heron.server.app import create_app
from heron.server.guards import archive_due
from heron.server.live import LiveSession
from heron.server.security import host_name
from heron.server.store import EventStore

BUNDLED = Path(__file__).resolve().parents[1] / "src" / "heron" / "data" / "scenes" / "FloorPlan1.json"


def client(db: Path, token: str | None = None, host: str = "127.0.0.1", **kw) -> TestClient:
    return TestClient(
        create_app(str(db), speed=50.0, token=token, host=host, **kw), base_url="http://127.0.0.1"
    )


@pytest.fixture
def console(tmp_path):
    with client(tmp_path / "c.db") as c:
        yield c


def test_a_path_as_scene_is_refused_without_reading_any_file(tmp_path, monkeypatch, console):
    secrets_dir = tmp_path / "private"
    secrets_dir.mkdir()
    (secrets_dir / "config.yaml").write_text("db_password: hunter2\n")
    (secrets_dir / "scene.json").write_text(BUNDLED.read_text())
    touched: list[str] = []
    real_open, real_stat = builtins.open, os.stat

    def spy_open(file, *a, **k):
        if str(secrets_dir) in str(file):
            touched.append(str(file))
        return real_open(file, *a, **k)

    def spy_stat(path, *a, **k):
        if str(secrets_dir) in str(path):
            touched.append(str(path))
        return real_stat(path, *a, **k)

    monkeypatch.setattr(builtins, "open", spy_open)
    monkeypatch.setattr(os, "stat", spy_stat)
    answers = []
    for ref in ("config.yaml", "scene.json", "missing.json", ""):
        path = str(secrets_dir / ref)
        r = console.post("/api/sessions", json={"goal": "make a salad", "scene": path})
        assert r.status_code == 422, r.text
        detail = r.json()["detail"]
        assert "hunter2" not in detail and "paths are not accepted" in detail
        answers.append(detail.replace(path[:80], "PATH"))
    assert len(set(answers)) == 1  # the same answer whether the file exists, is a scene, or a folder
    assert touched == []


def test_a_scene_json_body_and_a_bundled_name_are_accepted(console):
    body = json.loads(BUNDLED.read_text())
    r = console.post("/api/sessions", json={"goal": "make a salad", "scene": body})
    assert r.status_code == 201, r.text
    assert r.json()["scene"] == "FloorPlan1"
    assert (
        console.post("/api/sessions", json={"goal": "make a salad", "scene": "FloorPlan1"}).status_code == 201
    )
    bad = {**body, "agent_start": {"x": float("nan"), "z": 0}}
    r = console.post(
        "/api/sessions",
        content=json.dumps({"goal": "make a salad", "scene": bad}),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 422 and "finite" in json.dumps(r.json())


@pytest.mark.parametrize("number", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_nan_and_infinity_are_422_not_500(console, number):
    sid = console.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
    r = console.post(
        f"/api/sessions/{sid}/events",
        content='{"type": "pause", "minutes": NUMBER}'.replace("NUMBER", number),
        headers={"content-type": "application/json"},
    )
    assert r.status_code == 422, r.text
    assert "finite" in json.dumps(r.json())


def test_oversized_bodies_are_413_and_long_fields_are_not_echoed(console):
    sid = console.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
    big = json.dumps({"type": "started", "task": "x" * 2_000_000})
    r = console.post(f"/api/sessions/{sid}/events", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and len(r.content) < 500

    def chunks():
        yield b'{"type": "started", "task": "'
        for _ in range(30):
            yield b"x" * 100_000
        yield b'"}'

    r = console.post(
        f"/api/sessions/{sid}/events", content=chunks(), headers={"content-type": "application/json"}
    )
    assert r.status_code == 413
    r = console.post(f"/api/sessions/{sid}/events", json={"type": "started", "task": "y" * 5000})
    assert r.status_code == 422 and "y" * 200 not in r.text
    assert console.get(f"/api/sessions/{sid}").status_code == 200


def test_docs_are_served_without_a_cdn(console):
    assert console.get("/docs").status_code == 404
    assert console.get("/redoc").status_code == 404
    assert console.get("/openapi.json").json()["info"]["title"] == "HERON console"


@pytest.mark.parametrize("token", ["s3cret", "clé-секрет-🔑"])
def test_tokens_are_bytes_bearer_is_required_and_the_cookie_is_strict(tmp_path, token):
    with client(tmp_path / "t.db", token=token) as c:
        raw = token.encode()
        assert c.get("/api/sessions").status_code == 401
        assert c.get("/api/sessions", headers={"Authorization": b"Bearer " + raw}).status_code == 200
        assert c.get("/api/sessions", headers={"Authorization": raw}).status_code == 401  # no "Bearer"
        assert c.get("/api/sessions", headers={"Authorization": "Bearer ключ".encode()}).status_code == 401
        assert c.get("/api/sessions", headers={"Authorization": b"Bearer \xff\xfe"}).status_code == 401
        assert c.get("/api/sessions", params={"token": token}).status_code == 401  # never in a URL
        page = c.get("/", follow_redirects=False)
        assert page.status_code == 303 and page.headers["location"] == "/login"
        assert c.post("/login", data={"token": "wrong"}, follow_redirects=False).status_code == 401
        r = c.post("/login", data={"token": token}, follow_redirects=False)
        assert r.status_code == 303 and r.headers["location"] == "/"
        cookie = r.headers["set-cookie"].lower()
        assert "httponly" in cookie and "samesite=strict" in cookie and token.lower() not in cookie
        assert c.get("/api/sessions").status_code == 200  # the cookie now authorises
        assert c.get("/").status_code == 200


def test_loopback_serves_only_loopback_host_names(tmp_path):
    with client(tmp_path / "h.db") as c:
        assert c.get("/api/sessions", headers={"Host": "evil.example"}).status_code == 421
        assert c.get("/api/sessions", headers={"Host": "127.0.0.1.evil.example:8000"}).status_code == 421
        for host in ("127.0.0.1:8000", "localhost", "[::1]:8000"):
            assert c.get("/api/sessions", headers={"Host": host}).status_code == 200, host
    with client(tmp_path / "p.db", token="t", host="0.0.0.0") as c:
        assert (
            c.get(
                "/api/sessions", headers={"Host": "kitchen.example", "Authorization": "Bearer t"}
            ).status_code
            == 200
        )
    assert host_name(b"[::1]:80") == "::1" and host_name(b"LocalHost:1") == "localhost"


def test_a_server_with_a_broken_session_starts_and_serves_the_others(tmp_path):
    db = tmp_path / "b.db"
    with client(db) as c:
        good = c.post("/api/sessions", json={"goal": "make a salad"}).json()["id"]
        c.post(
            f"/api/sessions/{good}/events",
            json={"type": "started", "task": c.get(f"/api/sessions/{good}").json()["human"]["next"]},
        )
    store = EventStore(db)
    store.create(
        "gone", {"goal": "make a salad", "scene": "/etc/heron-scene.json", "speed": 50.0}, time.time()
    )
    store.create("garbled", {"goal": "make a salad", "scene": "FloorPlan1", "speed": 50.0}, time.time())
    store.append("garbled", {"type": "task_done", "agent": "nobody", "t": "soon"})
    with client(db) as c:
        listing = {s["id"]: s for s in c.get("/api/sessions").json()}
        assert set(listing) == {good, "gone", "garbled"}
        assert "broken" in listing["gone"] and "broken" in listing["garbled"]
        assert c.get("/api/sessions/gone").status_code == 409
        state = c.get(f"/api/sessions/{good}").json()
        assert state["human"]["current"] is not None  # the acknowledged event survived the restart


class FastLoop(asyncio.SelectorEventLoop):
    """An event loop whose clock runs `factor` times faster than real time (a fake clock)."""

    def __init__(self, factor: float) -> None:
        super().__init__()
        self.factor, self._zero = factor, time.monotonic()
        select = self._selector.select
        self._selector.select = lambda timeout=None: select(None if timeout is None else timeout / factor)

    def time(self) -> float:
        return self._zero + (time.monotonic() - self._zero) * self.factor


def test_waiters_stay_bounded_on_an_idle_session_with_a_listener_for_60_s_of_server_time(tmp_path):
    store = EventStore(tmp_path / "w.db")
    live = LiveSession("idle", {"goal": "make a salad", "scene": "FloorPlan1"}, time.time(), store, speed=1.0)
    counts: list[int] = []

    async def listener() -> None:  # what the SSE stream does for a connected browser
        version = -1
        while True:
            await live.changed(version, timeout=10.0)
            version = live.version

    async def run() -> None:
        live.start_robot()
        task = asyncio.get_running_loop().create_task(listener())
        loop = asyncio.get_running_loop()
        began = loop.time()
        while loop.time() - began < 60.0:
            await asyncio.sleep(1.0)
            counts.append(len(live._waiters))  # noqa: SLF001
        task.cancel()

    loop = FastLoop(factor=20.0)
    try:
        loop.run_until_complete(run())
    finally:
        loop.close()
    assert len(counts) >= 40
    assert max(counts) <= 3, counts


def test_finished_sessions_are_archived_and_not_rebuilt(tmp_path):
    db = tmp_path / "a.db"
    store = EventStore(db)
    store.create("old", {"goal": "make a salad", "scene": "FloorPlan1", "speed": 50.0}, time.time() - 7200)
    store.mark_finished("old", time.time() - 3600)
    with client(db, archive_after=60.0) as c:
        assert c.get("/api/sessions").json() == []
        r = c.get("/api/sessions/old")
        assert r.status_code == 410 and "archived" in r.json()["detail"]
    assert EventStore(db).is_archived("old")
    with sqlite3.connect(db) as raw:
        assert raw.execute("SELECT COUNT(*) FROM sessions WHERE id = 'old'").fetchone()[0] == 1  # kept


def test_archive_due_waits_for_the_configured_time(tmp_path):
    store = EventStore(tmp_path / "f.db")
    assert archive_due(store, ["s"], after=3600.0) == [] and not store.is_archived("s")
    assert store.finished_at("s") is not None  # first seen finished now: counted from here
    assert archive_due(store, ["s"], after=0.0) == ["s"]
    assert store.is_archived("s")
