"""The console's HTTP API (FastAPI): sessions, events, state, and a server-sent event stream.

Every accepted event is in SQLite before the answer goes out; on start the server
rebuilds every session from its latest snapshot and the events after it
(`heron.server.snapshots`; a session that cannot be rebuilt is listed as broken, the
others are served). Finished sessions are archived after
`archive_after` seconds: kept in the store, no longer rebuilt. The front door (Host
allow-list, body limit, token or session cookie) is `heron.server.security`. There is
no /docs page (Swagger UI loads from a CDN; the console works offline): the API is
described by /openapi.json.
"""

from __future__ import annotations

import asyncio
import gc
import json
import logging
import os
import sys
import time
import uuid
from collections.abc import AsyncIterator, Callable
from contextlib import AbstractAsyncContextManager, asynccontextmanager
from dataclasses import dataclass, field
from importlib import resources
from typing import Any, Literal

from fastapi import FastAPI, HTTPException, Request
from fastapi.responses import HTMLResponse, Response, StreamingResponse
from pydantic import BaseModel, ConfigDict, Field, field_validator

from heron.agents import Team
from heron.executors import RobotExecutor
from heron.executors.simulated import SimulatedRobot
from heron.limits import limit
from heron.scene import bundled_scene_names
from heron.server.guards import add_error_handlers, add_login, archive_due, archive_seconds
from heron.server.live import LiveSession, Rejected, Solvers, make_session, scene_dishes
from heron.server.reads import LONG_POLL, FastReads
from heron.server.security import LOOPBACK_HOSTS, Guard
from heron.server.store import EventStore
from heron.server.workers import share_plans, stop_sharing_plans, warm_up_planning
from heron.session import Session

#: Seconds of real time between two re-timings of every session's plan.
TICK_SECONDS = 0.25
#: Shortest real time between two states sent on one stream (the page animates in between).
STREAM_GAP = 0.25
#: Planner workers (at most one per core): goal changes that arrive together wait less.
PLANNERS = 2
#: How soon a thread of the server that asks for the interpreter gets it (Python's default:
#: 5 ms). Every answer waits on one: the disk writer, the worker pools' feeder and result
#: threads; while the loop is busy each hand-over cost up to the whole interval.
SWITCH_SECONDS = 0.001

log = logging.getLogger(__name__)


class NewSession(BaseModel):
    """A goal, in a bundled kitchen (`FloorPlan1`, `FloorPlan1:salad`, `FloorPlan5+standins`)
    or in a scene given as a JSON object (the format of `heron/data/scenes/`); never a path."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    goal: str = Field(min_length=1, max_length=300, examples=["make a salad"])
    scene: str | dict[str, Any] = Field("FloorPlan1")

    @field_validator("scene")
    @classmethod
    def _short_name(cls, value: str | dict[str, Any]) -> str | dict[str, Any]:
        if isinstance(value, str) and len(value) > 100:
            raise ValueError("a scene name is at most 100 characters")
        return value


class HumanEvent(BaseModel):
    """What the person did: started/done a task, pause (minutes), resume, a new instruction;
    "decline" a task ("not me"), "undecline" it (will do it after all), or "answer" the
    question asked when nobody else can do a declined task (`drop`: true gives up that part
    of the goal, false keeps the task with the person)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    type: Literal["started", "done", "pause", "resume", "utterance", "decline", "undecline", "answer"]
    task: str | None = Field(None, max_length=120)
    minutes: float | None = Field(None, gt=0, le=240)
    text: str | None = None
    drop: bool | None = None


_TYPES = {
    "started": "task_started",
    "done": "task_done",
    "pause": "pause",
    "resume": "resume",
    "utterance": "utterance",
    "decline": "task_declined",
    "undecline": "task_undeclined",
    "answer": "question_answered",
}


def event_data(body: HumanEvent) -> dict:
    """The Session input event (as a dict, before the server adds time and agent) a
    console request stands for; HTTPException 422 when a field it needs is missing."""
    data: dict = {"type": _TYPES[body.type]}
    if body.type == "started":
        if not body.task:
            raise HTTPException(422, "'started' needs the task the person started")
        data["task"] = body.task
    elif body.type == "done" and body.task:
        data["task"] = body.task
    elif body.type == "pause":
        data["duration"] = 60.0 * (body.minutes or 1.0)
    elif body.type == "utterance":
        data["text"] = body.text or ""
    elif body.type in ("decline", "undecline", "answer"):
        if not body.task:
            raise HTTPException(422, f"{body.type!r} needs the task it is about")
        if body.type == "answer" and body.drop is None:
            raise HTTPException(422, "'answer' needs drop: true (give up that part of the goal) or false")
        data["task"] = body.task
        if body.type == "answer":
            data["drop"] = body.drop
    return data


@dataclass
class Console:
    """The server's sessions: built, rebuilt after a restart, ticked, looked up."""

    store: EventStore
    speed: float
    executor: RobotExecutor | None
    team: Team | None
    solvers: Solvers | None
    archive_after: float
    planners: Solvers | None = None
    sessions: dict[str, LiveSession] = field(default_factory=dict)
    #: Stored sessions that could not be rebuilt, with the reason.
    broken: dict[str, str] = field(default_factory=dict)

    def build(self, sid: str, spec: dict, created: float, made: Session | None = None) -> LiveSession:
        """The live session `sid`: `made` (new, nothing stored yet), else rebuilt from the store."""
        run_speed = spec.get("speed", self.speed)
        robot = self.executor or SimulatedRobot(run_speed)
        return LiveSession(
            sid,
            spec,
            created,
            self.store,
            speed=run_speed,
            executor=robot,
            solvers=self.solvers,
            planners=self.planners,
            made=made,
        )

    def rebuild(self) -> None:
        """After a restart: every stored session, except archived ones and ones that fail."""
        now = time.time()
        for sid, spec, created in self.store.sessions():
            finished = self.store.finished_at(sid)
            if finished is not None and now - finished >= self.archive_after:
                self.store.archive(sid, now)  # finished long ago: archive without replaying it
                continue
            try:
                live = self.build(sid, spec, created)
            except Exception as exc:  # one bad session must not keep the others offline
                self.broken[sid] = f"{type(exc).__name__}: {exc}"[:300]
                log.warning("session %s cannot be rebuilt: %s", sid, self.broken[sid])
                continue
            self.sessions[sid] = live
            live.resume_robot()

    async def ticker(self) -> None:
        """Let time pass in every session: re-time late plans, re-plan when the verifier says so,
        snapshot busy sessions; archive sessions finished long enough ago."""
        last_archive = 0.0
        while True:
            await asyncio.sleep(TICK_SECONDS)
            for live in list(self.sessions.values()):
                live.tick()
                live.snapshot_if_due()  # so a restart replays only the tail
                await asyncio.sleep(0)  # requests are served between two sessions' ticks
            if time.monotonic() - last_archive >= min(5.0, max(0.05, self.archive_after / 4)):
                last_archive = time.monotonic()
                await self.archive()

    async def archive(self) -> None:
        """Archive the sessions finished long enough ago (the store's commits in a thread)."""
        finished = [sid for sid, live in self.sessions.items() if live.session.finished()]
        if finished:
            for sid in await asyncio.to_thread(archive_due, self.store, finished, self.archive_after):
                self.sessions.pop(sid, None)

    def get(self, sid: str) -> LiveSession:
        if sid in self.broken:
            why = self.broken[sid]
            raise HTTPException(409, f"session {sid} could not be rebuilt after a restart: {why}")
        if sid not in self.sessions:
            if self.store.is_archived(sid):
                raise HTTPException(410, f"session {sid} is finished and archived; its events are kept")
            raise HTTPException(404, f"unknown session {sid[:40]!r}; create one with POST /api/sessions")
        return self.sessions[sid]

    async def create(self, body: NewSession) -> bytes:
        """A new session; its state as JSON."""
        sid = uuid.uuid4().hex[:12]
        spec = {"goal": body.goal, "scene": body.scene, "speed": self.speed}
        if self.team is not None:
            spec["team"] = self.team.model_dump(mode="json")
        try:  # decomposed, estimated and planned in a worker process: the loop serves others
            made = await make_session(spec, self.solvers)
        except Rejected as exc:
            raise HTTPException(exc.status, str(exc)) from None
        live = self.build(sid, spec, time.time(), made)
        live.created = time.time()  # the session clock starts once the first plan is ready
        await asyncio.to_thread(self.store.create, sid, spec, live.created)
        self.sessions[sid] = live
        live.start_robot()
        return live.state_json()


def create_app(
    db: str = "heron.db",
    speed: float = 1.0,
    token: str | None = None,
    executor: RobotExecutor | None = None,
    team: Team | None = None,
    workers: int | None = None,
    host: str = "127.0.0.1",
    archive_after: float | None = None,
) -> FastAPI:
    """The console app. `executor` runs every robot task (default: `SimulatedRobot` at
    `speed`); `team` replaces the default one human + one robot; `workers` is the number
    of solver processes (default: one per core; 0 solves in the request thread); `host`
    is the address it is bound to (loopback: Host allow-list); finished sessions are
    archived `archive_after` seconds after they end (default HERON_ARCHIVE_AFTER)."""
    solvers = Solvers(workers) if workers != 0 else None
    # goal changes are worked out while their answer waits: at the server's own priority
    planners = Solvers(min(PLANNERS, os.cpu_count() or 1), niceness=0) if workers != 0 else None
    after = archive_after if archive_after is not None else archive_seconds()
    console = Console(EventStore(db), speed, executor, team, solvers, after, planners=planners)
    app = FastAPI(
        title="HERON console",
        version="0.1.0",
        lifespan=_lifespan(console),
        description="Plan, run and re-plan a human-robot kitchen session live.",
        docs_url=None,
        redoc_url=None,
    )
    # inside the Guard (added after it: the last added runs first), in front of FastAPI
    app.add_middleware(FastReads, lookup=console.sessions.get, event=_fast_event)
    app.add_middleware(
        Guard, token=token, loopback_only=host in LOOPBACK_HOSTS, max_body=int(limit("max_body_bytes"))
    )
    add_error_handlers(app)
    add_login(app, token)
    _page_routes(app)
    _session_routes(app, console)
    return app


async def _fast_event(live: LiveSession, body: bytes) -> tuple[int, bytes] | None:
    """`POST /api/sessions/{id}/events` of a live session, as the route answers it, for
    `FastReads`; None when the body is not a valid event (FastAPI then answers it, with
    its own 422)."""
    try:
        data = event_data(HumanEvent.model_validate(json.loads(body)))
    except (ValueError, HTTPException):  # bad JSON, a ValidationError, a missing field
        return None
    try:
        return 200, await live.apply(data)
    except Rejected as exc:  # as FastAPI renders the route's HTTPException
        detail = json.dumps({"detail": str(exc)}, ensure_ascii=False, separators=(",", ":"))
        return exc.status, detail.encode()


def _lifespan(console: Console) -> Callable[[FastAPI], AbstractAsyncContextManager[None]]:
    """Start (warm the workers, rebuild the sessions, tick) and stop the console."""
    solvers, planners = console.solvers, console.planners

    @asynccontextmanager
    async def lifespan(_app: FastAPI) -> AsyncIterator[None]:
        switch = sys.getswitchinterval()
        sys.setswitchinterval(SWITCH_SECONDS)
        plans = None
        if solvers is not None and planners is not None:
            await asyncio.to_thread(warm_up_planning)  # before the workers fork: they inherit it
            plans = share_plans()  # after the warm-up, which forgets what it planned
        # Modules and warm-up live as long as the server: freeze them, so a full collection
        # does not scan them (about 150,000 objects, a 60 ms pause idle, more under load).
        gc.collect()
        gc.freeze()
        if solvers is not None and planners is not None:
            await asyncio.to_thread(solvers.warm)
            await asyncio.to_thread(planners.warm)
        console.rebuild()
        task = asyncio.get_running_loop().create_task(console.ticker())
        try:
            yield
        finally:
            task.cancel()
            for pool in (solvers, planners):
                if pool is not None:
                    pool.close()
            console.store.close()  # what is queued reaches the disk
            if plans is not None:
                stop_sharing_plans(plans)
            sys.setswitchinterval(switch)
            gc.unfreeze()

    return lifespan


def _page_routes(app: FastAPI) -> None:
    """The page, its static files, and the lists of kitchens and dishes it offers."""

    @app.get("/", response_class=HTMLResponse, include_in_schema=False)
    async def page() -> str:
        return (resources.files("heron.server") / "static" / "index.html").read_text(encoding="utf-8")

    @app.get("/static/{name}", include_in_schema=False)
    async def static(name: str) -> Response:
        folder = resources.files("heron.server") / "static"
        if name not in {p.name for p in folder.iterdir()}:
            raise HTTPException(404, f"no static file {name!r}")
        kinds = {".js": "text/javascript", ".css": "text/css"}
        kind = next((k for suffix, k in kinds.items() if name.endswith(suffix)), "text/plain")
        return Response((folder / name).read_text(encoding="utf-8"), media_type=kind)

    @app.get("/api/scenes")
    async def scenes() -> list[str]:
        """The bundled kitchens a session can use."""
        return bundled_scene_names()

    @app.get("/api/scenes/{name}/dishes")
    async def dishes(name: str) -> list[dict]:
        """Every known dish, whether this kitchen supports it, and the goal to type for it."""
        if name not in bundled_scene_names():
            raise HTTPException(404, f"unknown scene {name!r}; GET /api/scenes lists them")
        return await asyncio.to_thread(scene_dishes, name)


def _session_routes(app: FastAPI, console: Console) -> None:
    """Create, list and read sessions, post a person's events, stream a session's states."""

    @app.post("/api/sessions", status_code=201)
    async def create(body: NewSession) -> Response:
        return Response(await console.create(body), status_code=201, media_type="application/json")

    @app.get("/api/sessions")
    async def listing() -> list[dict]:
        live = [
            {"id": s.id, "goal": s.spec["goal"], "finished": s.session.finished()}
            for s in console.sessions.values()
        ]
        return live + [{"id": sid, "broken": why} for sid, why in console.broken.items()]

    @app.get("/api/sessions/{sid}")
    async def state(sid: str, newer_than: int | None = None) -> Response:
        """The session's state; with `newer_than=VERSION`, once it is newer than that version
        (at most 10 s later): long polling, for a client without server-sent events. (A live
        session's reads are answered by `FastReads` before they get here, the same way.)"""
        live = console.get(sid)
        if newer_than is not None:
            await live.changed(newer_than, timeout=LONG_POLL)
        return Response(live.state_json(), media_type="application/json")

    @app.get("/api/sessions/{sid}/schedule")
    async def schedule(sid: str) -> dict:
        return console.get(sid).session.schedule.to_dict()

    @app.post("/api/sessions/{sid}/events")
    async def event(sid: str, body: HumanEvent, wait: bool = False) -> Response:
        """Apply the person's event; the answer is the state with the plan re-timed to it
        (`replanning`: its re-plan is being solved and comes by the stream). `wait=true`:
        answer once that re-plan is installed."""
        live = console.get(sid)
        try:
            answer = await live.apply(event_data(body), wait)
            return Response(answer, media_type="application/json")
        except Rejected as exc:
            raise HTTPException(exc.status, str(exc)) from None

    _stream_route(app, console)


def _stream_route(app: FastAPI, console: Console) -> None:
    """A session's states as server-sent events, one each time it changes or its plan is
    re-timed to the clock (keep-alives between)."""

    @app.get("/api/sessions/{sid}/stream")
    async def stream(sid: str, request: Request) -> StreamingResponse:
        live = console.get(sid)

        async def events():
            stamp = -1
            while not await request.is_disconnected():
                await live.moved(stamp, timeout=10.0)
                if live.stamp != stamp:
                    stamp = live.stamp
                    data = live.snapshot()
                    yield f"event: state\nid: {live.version}\ndata: {data}\n\n"
                    await asyncio.sleep(STREAM_GAP)  # a plan sliding with the clock changes all the time
                else:
                    yield ": keep-alive\n\n"
                if live.session.finished() and stamp == live.stamp:
                    await asyncio.sleep(0.5)

        return StreamingResponse(
            events(),
            media_type="text/event-stream",
            headers={"Cache-Control": "no-cache", "X-Accel-Buffering": "no"},
        )
