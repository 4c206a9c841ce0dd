"""Plain state reads answered before FastAPI (`FastReads`), and what wakes whom: a re-timing
to the clock is sent to the page's stream but is not a new version for long polls."""

from __future__ import annotations

import asyncio
import json
import threading
import time

import pytest

pytest.importorskip("fastapi")

from fastapi.testclient import TestClient

from heron.server.app import create_app
from heron.server.live import LiveSession
from heron.server.reads import FastReads, newer_than
from heron.server.store import EventStore

SPEC = {"goal": "make a salad", "scene": "FloorPlan1"}


class Kept:
    """A stand-in live session: fixed bytes, a version, and a wake-up the test controls."""

    def __init__(self, version: int) -> None:
        self.version, self.woken = version, asyncio.Event()

    def state_json(self) -> bytes:
        return b'{"now": 1.5, "version": %d}' % self.version

    async def changed(self, version: int, timeout: float) -> None:
        if self.version <= version:
            await asyncio.wait_for(self.woken.wait(), timeout)


def call(app: FastReads, path: str, query: bytes = b"", method: str = "GET") -> tuple[list[dict], bool]:
    """(messages sent, whether the request went on to the app behind)."""
    sent: list[dict] = []
    behind: list[bool] = []

    async def inner(*_asgi) -> None:
        behind.append(True)

    async def receive() -> dict:
        return {"type": "http.request", "body": b""}

    async def send(message: dict) -> None:
        sent.append(message)

    app.app = inner
    scope = {"type": "http", "method": method, "path": path, "query_string": query}
    asyncio.run(app(scope, receive, send))
    return sent, bool(behind)


def test_a_live_session_read_is_its_kept_bytes_and_everything_else_goes_to_fastapi():
    live = Kept(version=4)
    reads = FastReads(None, {"abc": live}.get)
    sent, behind = call(reads, "/api/sessions/abc")
    assert not behind
    assert sent[0]["status"] == 200
    headers = dict(sent[0]["headers"])
    assert headers[b"content-type"] == b"application/json"
    assert headers[b"content-length"] == str(len(live.state_json())).encode()
    assert sent[1]["body"] == live.state_json()
    assert not call(reads, "/api/sessions/abc", b"newer_than=3")[1]  # already newer: at once
    for path, query, method in [
        ("/api/sessions/nope", b"", "GET"),  # unknown (or archived, broken): FastAPI's 404/409/410
        ("/api/sessions/abc/schedule", b"", "GET"),
        ("/api/sessions/abc", b"newer_than=x", "GET"),  # FastAPI's 422
        ("/api/sessions/abc", b"newer_than=1&x=2", "GET"),
        ("/api/sessions/abc", b"other=1", "GET"),
        ("/api/sessions/abc", b"", "POST"),
        ("/api/sessions", b"", "GET"),
    ]:
        sent, behind = call(reads, path, query, method)
        assert behind and not sent, (path, query, method)


def test_newer_than_is_parsed_as_fastapi_would_or_left_to_it():
    assert newer_than(b"") is None
    assert newer_than(b"newer_than=12") == 12 and newer_than(b"newer_than=-1") == -1
    for query in (b"newer_than=", b"newer_than=1.5", b"newer_than=+1", b"newer=1", b"newer_than=1&a=b"):
        assert newer_than(query) is False, query


def test_a_long_poll_waits_for_a_newer_version():
    live = Kept(version=4)
    reads = FastReads(None, {"abc": live}.get)

    async def run() -> list[dict]:
        sent: list[dict] = []

        async def send(message: dict) -> None:
            sent.append(message)

        async def receive() -> dict:
            return {"type": "http.request", "body": b""}

        scope = {"type": "http", "method": "GET", "path": "/api/sessions/abc"}
        scope["query_string"] = b"newer_than=4"
        poll = asyncio.get_running_loop().create_task(reads(scope, receive, send))
        await asyncio.sleep(0.05)
        assert sent == [] and not poll.done()  # version 4 is not newer than 4: still waiting
        live.version = 5
        live.woken.set()
        await asyncio.wait_for(poll, 5.0)
        return sent

    sent = asyncio.run(run())
    assert json.loads(sent[1]["body"])["version"] == 5


def test_reads_pass_the_guard_and_match_the_fastapi_answer(tmp_path):
    app = create_app(str(tmp_path / "r.db"), speed=1.0, token="t0k")
    auth = {"Authorization": "Bearer t0k"}
    with TestClient(app, base_url="http://127.0.0.1") as c:
        sid = c.post("/api/sessions", json=SPEC, headers=auth).json()["id"]
        assert c.get(f"/api/sessions/{sid}").status_code == 401  # the token is checked first
        assert c.get(f"/api/sessions/{sid}", headers={**auth, "Host": "evil.example"}).status_code == 421
        fast = c.get(f"/api/sessions/{sid}", headers=auth)
        routed = c.get(f"/api/sessions/{sid}", params={"via": "fastapi"}, headers=auth)
        assert fast.status_code == routed.status_code == 200
        assert fast.headers["content-type"] == routed.headers["content-type"] == "application/json"
        a, b = fast.json(), routed.json()
        assert a.keys() == b.keys() and a["id"] == b["id"] == sid and a["goal"] == "make a salad"
        assert c.get("/api/sessions/nope", headers=auth).status_code == 404
        bad = c.get(f"/api/sessions/{sid}", params={"newer_than": "soon"}, headers=auth)
        assert bad.status_code == 422 and bad.json()["detail"]


def test_a_re_timing_wakes_the_stream_but_is_not_a_new_version(tmp_path):
    store = EventStore(tmp_path / "v.db")
    created = time.time()
    store.create("s", SPEC, created)
    live = LiveSession("s", SPEC, created, store, speed=1.0)  # no workers: re-plans solved in place
    s = live.session

    async def run() -> None:
        task = s.remaining_for("human")[0]
        await live.apply({"type": "task_started", "task": task})
        ex = s.running["human"]
        end = ex.start + ex.planned
        version, stamp = live.version, live.stamp
        loop = asyncio.get_running_loop()
        poll = loop.create_task(live.changed(version, timeout=30.0))  # a long poll
        stream = loop.create_task(live.moved(stamp, timeout=30.0))  # the page's stream
        await asyncio.sleep(0)
        late = end + s.config.epsilon / 2  # late, but not yet by more than epsilon: no report
        assert live.tick(late)
        await asyncio.sleep(0)
        state = live.state()
        entry = next(e for e in state["schedule"]["entries"] if e["task"] == task)
        assert state["now"] == pytest.approx(late, abs=1e-3) and entry["end"] >= late - 1e-3
        assert live.version == version and state["version"] == version
        assert live.stamp == stamp + 1 and stream.done() and not poll.done()
        assert live.tick(end + 2 * s.config.epsilon)  # now over epsilon: a progress report, a re-plan
        await asyncio.sleep(0)
        assert live.version > version and poll.done()
        assert [type(e).__name__ for e in s.events].count("Progress") == 1

    try:
        asyncio.run(run())
    finally:
        store.close()


def test_the_results_and_instructions_in_a_state_follow_every_event(tmp_path):
    store = EventStore(tmp_path / "r.db")
    store.create("s", SPEC, time.time())
    live = LiveSession("s", SPEC, time.time(), store, speed=1.0)

    async def run() -> None:
        task = live.session.remaining_for("human")[0]
        await live.apply({"type": "task_started", "task": task})
        before = live.state()
        assert before["results"]["total_steps"] == 0 and before["utterances"] == []
        live.tick(live.session.now + 500.0)  # far past the plan: re-timed and re-planned
        late = live.state()
        assert late["results"] == live.session.results() and late["results"]["replanning_count"] == 1
        await live.apply({"type": "task_done"})
        done = live.state()
        assert done["results"]["total_steps"] == 1 and done["results"] == live.session.results()
        await live.apply({"type": "utterance", "text": "make salad with tomato not apple"})
        said = live.state()
        assert [u["text"] for u in said["utterances"]] == ["make salad with tomato not apple"]
        assert said["results"]["goal_changed"] and said["results"] == live.session.results()

    try:
        asyncio.run(run())
    finally:
        store.close()


def test_an_event_is_answered_before_fastapi_only_when_it_is_valid_json_without_a_query():
    live = Kept(version=4)
    seen: list[bytes] = []

    async def event(_live: object, body: bytes) -> tuple[int, bytes] | None:
        seen.append(body)
        return None if body == b"{}" else (200, b'{"ok": 1}')

    reads = FastReads(None, {"abc": live}.get, event=event)

    def post(query: bytes, body: bytes, kind: bytes = b"application/json") -> tuple[list[dict], bool]:
        sent: list[dict] = []
        behind: list[bytes] = []

        async def inner(_scope, receive, _send) -> None:
            behind.append((await receive())["body"])  # the body reaches FastAPI whole

        async def receive() -> dict:
            return {"type": "http.request", "body": body}

        async def send(message: dict) -> None:
            sent.append(message)

        reads.app = inner
        scope = {"type": "http", "method": "POST", "path": "/api/sessions/abc/events", "query_string": query}
        scope["headers"] = [(b"content-type", kind)]
        asyncio.run(reads(scope, receive, send))
        assert not behind or behind == [body]
        return sent, bool(behind)

    sent, behind = post(b"", b'{"type": "done"}')
    assert not behind and sent[0]["status"] == 200 and sent[1]["body"] == b'{"ok": 1}'
    assert post(b"", b"{}") == ([], True)  # the handler declined it: FastAPI answers
    assert post(b"wait=true", b'{"type": "done"}') == ([], True)
    assert post(b"", b'{"type": "done"}', b"text/plain") == ([], True)
    assert seen == [b'{"type": "done"}', b"{}"]


def test_events_answered_before_fastapi_match_the_route_s_answers(tmp_path):
    app = create_app(str(tmp_path / "e.db"), speed=1.0, workers=0)
    with TestClient(app, base_url="http://127.0.0.1") as c:
        sid = c.post("/api/sessions", json=SPEC).json()["id"]
        url = f"/api/sessions/{sid}/events"
        first = c.get(f"/api/sessions/{sid}").json()["human"]["next"]
        bodies = [
            '{"type": "done"}',  # nothing started: the session's 409
            '{"type": "started"}',  # no task: event_data's 422
            '{"type": "dance"}',  # not an event: FastAPI's validation 422
            '{"type": "pause", "minutes": NaN}',
            '{"type": "started", "task": "juggle_Apple"}',
            "not json",
        ]
        for body in bodies:
            fast = c.post(url, content=body, headers={"content-type": "application/json"})
            routed = c.post(url + "?wait=false", content=body, headers={"content-type": "application/json"})
            assert (fast.status_code, fast.json()) == (routed.status_code, routed.json()), body
            assert fast.status_code in (409, 422) and fast.json()["detail"], body
        started = c.post(url, json={"type": "started", "task": first})
        assert started.status_code == 200 and started.json()["human"]["current"] == first
        again = c.post(url + "?wait=false", json={"type": "started", "task": first})
        assert again.status_code == 409 and first in again.json()["detail"]


def test_a_read_never_waits_for_a_write(tmp_path, monkeypatch):
    """While an event waits for the disk (the store's writer held up here), a read of the
    session answers at once, from the last snapshot: the state before that event."""
    store = EventStore(tmp_path / "c.db")
    store.create("s", SPEC, time.time())
    live = LiveSession("s", SPEC, time.time(), store, speed=1.0)
    disk = threading.Event()
    write = EventStore._write  # noqa: SLF001

    def held_up(self: EventStore, batch: list) -> None:
        disk.wait(30)
        write(self, batch)

    monkeypatch.setattr(EventStore, "_write", held_up)
    reads = FastReads(None, {"s": live}.get)
    task = live.session.remaining_for("human")[0]

    async def run() -> tuple[dict, bool, dict]:
        before = live.version
        event = asyncio.get_running_loop().create_task(live.apply({"type": "task_started", "task": task}))
        await asyncio.sleep(0.05)
        assert not event.done()  # waiting for its write
        sent: list[dict] = []

        async def send(message: dict) -> None:
            sent.append(message)

        async def receive() -> dict:
            return {"type": "http.request", "body": b""}

        scope = {"type": "http", "method": "GET", "path": "/api/sessions/s", "query_string": b""}
        await asyncio.wait_for(reads(scope, receive, send), 5.0)  # answered with the write still held up
        read = json.loads(sent[1]["body"])
        still = not event.done()
        disk.set()
        after = json.loads(await event)
        assert read["version"] == before
        return read, still, after

    try:
        read, still, after = asyncio.run(run())
    finally:
        disk.set()
        store.close()
    assert still and read["human"]["current"] is None
    assert after["human"]["current"] == task and after["version"] > read["version"]
