"""Console load benchmark: 50 concurrent sessions on loopback, event-to-new-schedule latency.

Run: `.venv/bin/python benchmarks/bench_console.py [--sessions 50] [--speeds 10,50]`. For
each speed it starts `heron serve` on a free loopback port, drives every session as a
person would (start, done, one pause, one goal change; `--think S`: each event S seconds
after the state that shows it is due; `--people paced`: on the session's clock, each
person resuming when their pause ends, starting a task at its planned start and done after
kappa x its planned time, kappa seeded per person in [0.7, 1.3], instead of the default
eager people who send each event the moment the state allows it), and prints one table (p50, p90,
p99, max) of, for each event that asks for a re-plan: posting it to the answer, whose
schedule is the plan re-timed to the event ("event -> answer"), and posting it to the
first state whose re-plan covers it, the solver's schedule, read by long polling
GET /api/sessions/{id}?newer_than=VERSION until nothing is left to solve ("event ->
solved re-plan") (`asked_replan` says which events ask), and where that time went in
the server (the state's `solve_timing` of the re-plan: waiting for a worker, building the
request, to and from the worker, in it, installing the result); of the answer to every
accepted event; of plain state reads GET /api/sessions/{id} and of creating a session;
with how many sessions finished and the re-plans of all sessions by trigger. Targets (issue 13): event -> new
schedule p99 <= 100 ms at speed 10, read p99 <= 20 ms at both speeds. Requests are
bounded in number and time; it stops by itself.

`--restart [--events 10000]` instead prints the restart table (issue 11, target <= 1 s):
one session with that many stored events rebuilt by full replay and from its latest
snapshot plus the tail, in the same run (`bench_restart.py`).
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import os
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import httpx
import numpy as np
from rich.console import Console
from rich.table import Table


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Http:
    """One person's keep-alive HTTP/1.1 connection, written on asyncio streams: a general
    client (httpx's pool scans every connection per request) spent more CPU than the server
    it measured, and its own queueing showed up as the server's latency."""

    def __init__(self, host: str, port: int) -> None:
        self.host, self.port = host, port
        self.reader: asyncio.StreamReader | None = None
        self.writer: asyncio.StreamWriter | None = None
        self.used = 0.0

    async def request(self, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
        """(status, JSON answer); reconnects first when the server may have closed the
        connection as idle (uvicorn: after 5 s), so a request is never sent twice."""
        if self.writer is None or time.monotonic() - self.used > 3.0:
            await self.close()
            self.reader, self.writer = await asyncio.open_connection(self.host, self.port)
        assert self.reader is not None and self.writer is not None
        data = json.dumps(body).encode() if body is not None else b""
        head = f"{method} {path} HTTP/1.1\r\nHost: {self.host}:{self.port}\r\nContent-Length: {len(data)}\r\n"
        self.writer.write((head + "Content-Type: application/json\r\n\r\n").encode() + data)
        status = int((await self.reader.readline()).split()[1])
        length = 0
        while (line := await self.reader.readline()) not in (b"\r\n", b""):
            name, _, value = line.decode().partition(":")
            if name.lower() == "content-length":
                length = int(value)
        answer = await self.reader.readexactly(length)
        self.used = time.monotonic()
        return status, json.loads(answer) if answer else {}

    async def close(self) -> None:
        if self.writer is not None:
            self.writer.close()
            with contextlib.suppress(OSError):
                await self.writer.wait_closed()
            self.writer = None


@dataclass
class Latencies:
    """Seconds, per kind of request, over all sessions of one run."""

    answer: list[float] = field(default_factory=list)
    every: list[float] = field(default_factory=list)  # answers to every event, re-plan or not
    solved: list[float] = field(default_factory=list)
    read: list[float] = field(default_factory=list)
    create: list[float] = field(default_factory=list)  # POST /api/sessions to the new session
    #: For each solved re-plan, where its time went in the server (the state's `solve_timing`).
    stages: dict[str, list[float]] = field(default_factory=dict)
    superseded: int = 0  # solved re-plans whose first solve was dropped for a newer state
    by_type: dict[str, list[float]] = field(default_factory=dict)  # answers, by event type
    unsolved: int = 0  # re-plans still not installed after SOLVE_WAIT
    triggers: Counter = field(default_factory=Counter)
    #: How late the client's own event loop woke a 5 ms sleep, each time: what a response
    #: waits in the client (all 50 people in one process, on the server's cores) before
    #: its latency is taken; part of every latency above, not subtracted.
    client_lag: list[float] = field(default_factory=list)


async def watch_lag(lat: Latencies) -> None:
    """Sample the client loop's lateness until cancelled."""
    while True:
        t0 = time.perf_counter()
        await asyncio.sleep(0.005)
        lat.client_lag.append(max(0.0, time.perf_counter() - t0 - 0.005))


#: Longest wait for a re-plan to be installed before it is counted as unsolved.
SOLVE_WAIT = 60.0


#: The server's `solve_timing` of a re-plan, in the order it happens, as the table names it.
STAGES = {
    "queued": "waiting for a worker",
    "build": "building the request",
    "transfer": "to and from the worker",
    "worker": "in the worker (wall)",
    "worker_cpu": "in the worker (CPU)",
    "install": "result to installed",
}


async def solved_after(
    client: Http, sid: str, st: dict, before: int, t0: float, lat: Latencies
) -> float | None:
    """Seconds from `t0` to the first state with a re-plan after `before` and none pending;
    the server's timing of the re-plan that ended the wait goes to `lat.stages`."""
    while st["replanning"] or len(st["replans"]) <= before:
        if time.perf_counter() - t0 > SOLVE_WAIT or st["finished"]:
            return None
        _, st = await client.request("GET", f"/api/sessions/{sid}?newer_than={st['version']}")
    took = time.perf_counter() - t0
    timing = st.get("solve_timing") or {}
    for key in STAGES:
        if key in timing:
            lat.stages.setdefault(key, []).append(timing[key])
    lat.superseded += bool(timing.get("superseded"))
    return took


#: Events the console always re-plans on (its `replan_on`: pause, resume, goal change).
ALWAYS_REPLAN = ("pause", "resume", "utterance")


def asked_replan(kind: str, st: dict, answer: dict, before: int) -> bool:
    """Whether this event asked for a re-plan: one was installed by its answer, or one is
    pending and either the event always asks for one or none was pending just before it.
    (Not "any re-plan pending": how long an earlier one stays pending would then decide
    which 'done' and 'started' answers are counted.)"""
    if len(answer["replans"]) > before:
        return True
    return bool(answer["replanning"]) and (kind in ALWAYS_REPLAN or not st["replanning"])


#: The script every person follows: one pause, the resume, one goal change, then work.
GOAL_CHANGE = "make salad with tomato not apple"
#: A paced person's speed factor: each task takes its planned time x kappa, kappa drawn
#: once per person from this range (the human model's kappa range) by a seeded generator.
KAPPA = (0.7, 1.3)


def scripted_event(done: dict) -> dict | None:
    """The person's next event by the script, once their current task is running (`done`
    says which scripted events were sent); None: the task is only to be finished."""
    if not done["paused"]:
        done["paused"] = True
        return {"type": "pause", "minutes": 0.1}
    if not done["said"]:
        done["said"] = True
        return {"type": "utterance", "text": GOAL_CHANGE}
    return None


def due(st: dict, done: dict, kappa: float | None) -> tuple[dict | None, float]:
    """(event, session seconds until it is due) for this state. `kappa` None: an eager
    person, every event due at once; otherwise a paced one, who resumes when the pause
    ends, starts a task at its planned start and is done after its planned time x kappa."""
    h, now = st["human"], st["now"]
    if h["current"]:
        if h["paused_until"] and done["paused"]:
            wait = 0.0 if kappa is None else h["paused_until"] - now
            return ({"type": "resume"} if wait <= 0 else None), wait
        event = scripted_event(done)
        if event is not None:
            return event, 0.0
        if kappa is None:
            return {"type": "done"}, 0.0
        run = st["running"][h["id"]]
        wait = run["start"] + run["planned"] * kappa - now
        return ({"type": "done"} if wait <= 0 else None), wait
    if h["next"] and (kappa is None or h["next_ready"]):
        wait = 0.0 if kappa is None else (h["next_start"] or now) - now
        return ({"type": "started", "task": h["next"]} if wait <= 0 else None), wait
    return None, 0.0


async def person(
    client: Http, goal: str, lat: Latencies, deadline: float, think: float = 0.0, kappa: float | None = None
) -> bool:
    """One person's session, each event sent `think` seconds after the state that shows
    it is due. `kappa` None (eager): at once, as fast as the server answers: then nearly
    every person is always waiting for a solve, and the solved re-plan waits about people
    x a solve's time / workers, Little's law. Otherwise paced (`due`): on the session's
    clock, as a person working at kappa x the planned times would."""
    t0 = time.perf_counter()
    status, created = await client.request("POST", "/api/sessions", {"goal": goal})
    if status != 201:
        raise SystemExit(f"POST /api/sessions answered {status}: {str(created)[:300]}")
    lat.create.append(time.perf_counter() - t0)
    sid = created["id"]
    done = {"paused": False, "said": False}
    while time.time() < deadline:
        t0 = time.perf_counter()
        _, st = await client.request("GET", f"/api/sessions/{sid}")
        lat.read.append(time.perf_counter() - t0)
        if st["finished"]:
            lat.triggers.update(t for r in st["replans"][1:] for t in r["trigger"].split("+"))
            return bool(st["results"]["success"])
        event, wait = due(st, done, kappa)
        if event is None:  # look again when it is due, or in 0.1 s (a re-plan may move it)
            await asyncio.sleep(min(max(wait / st["speed"], 0.005), 0.1) if wait > 0 else 0.1)
            continue
        if think:
            await asyncio.sleep(think)
        await send(client, sid, st, event, lat)
    return False


async def send(client: Http, sid: str, st: dict, event: dict, lat: Latencies) -> None:
    """Post one event and record its answer's latency (and, when it asked for a re-plan,
    the time until that re-plan is installed)."""
    before = len(st["replans"])
    t0 = time.perf_counter()
    status, answer = await client.request("POST", f"/api/sessions/{sid}/events", event)
    elapsed = time.perf_counter() - t0
    if status != 200:
        await asyncio.sleep(0.1)
        return
    lat.every.append(elapsed)
    if asked_replan(event["type"], st, answer, before):
        lat.answer.append(elapsed)
        lat.by_type.setdefault(event["type"], []).append(elapsed)
        solved = await solved_after(client, sid, answer, before, t0, lat)
        if solved is None:
            lat.unsolved += 1
        else:
            lat.solved.append(solved)


def kappas(people: str, sessions: int, seed: int) -> list[float | None]:
    """Each person's kappa: None for eager people, else drawn from KAPPA (seeded)."""
    if people == "eager":
        return [None] * sessions
    return [float(k) for k in np.random.default_rng(seed).uniform(*KAPPA, sessions)]


async def run(port: int, timeout: float, think: float, paces: list[float | None]) -> tuple[int, Latencies]:
    lat = Latencies()
    clients = [Http("127.0.0.1", port) for _ in paces]
    deadline = time.time() + timeout
    watcher = asyncio.get_running_loop().create_task(watch_lag(lat))
    try:
        ok = await asyncio.gather(
            *(person(c, "make a salad", lat, deadline, think, k) for c, k in zip(clients, paces, strict=True))
        )
    finally:
        watcher.cancel()
        for c in clients:
            await c.close()
    return sum(ok), lat


def pct(values: list[float], q: float) -> float:
    """The q-th percentile, interpolated between observed values (never above the maximum)."""
    if len(values) < 2:
        return values[0] if values else 0.0
    return statistics.quantiles(values, n=100, method="inclusive")[int(q) - 1]


def cpu(who: int) -> float:
    """CPU seconds so far of this process (RUSAGE_SELF: the client, all 50 people) or of its
    ended children (RUSAGE_CHILDREN: the server, with its workers)."""
    usage = resource.getrusage(who)
    return usage.ru_utime + usage.ru_stime


def measure(
    speed: float, timeout: float, think: float, paces: list[float | None]
) -> tuple[int, Latencies, float]:
    """Serve at `speed`, drive one person per entry of `paces` at once; (finished,
    latencies, wall seconds)."""
    port = free_port()
    db = Path(tempfile.mkdtemp()) / "load.db"
    cmd = [
        sys.executable,
        "-m",
        "heron.cli",
        "serve",
        "--port",
        str(port),
        "--db",
        str(db),
        "--speed",
        str(speed),
    ]
    errors = (db.parent / "server.log").open("w")
    server = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=errors)
    url = f"http://127.0.0.1:{port}"
    try:
        for _ in range(900):
            try:
                httpx.get(url + "/openapi.json", timeout=1)
                break
            except httpx.HTTPError:
                time.sleep(0.2)
        t0 = time.time()
        try:
            finished, lat = asyncio.run(run(port, timeout, think, paces))
        except (OSError, asyncio.IncompleteReadError, ValueError) as exc:
            log = (db.parent / "server.log").read_text(errors="replace")[-3000:]
            raise SystemExit(f"the load failed ({exc!r}); the server said:\n{log}") from None
        return finished, lat, time.time() - t0
    finally:
        stop(server)
        errors.close()


def stop(server: subprocess.Popen) -> None:
    """End the server (and so its solver workers); kill it if it does not stop in 30 s."""
    server.terminate()
    try:
        server.wait(timeout=30)
    except subprocess.TimeoutExpired:
        server.kill()
        server.wait(timeout=30)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--sessions", type=int, default=50)
    ap.add_argument("--speeds", default="10,50", help="session seconds per real second, comma-separated")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds before the load stops")
    ap.add_argument("--think", type=float, default=0.0, help="seconds a person waits before each event")
    ap.add_argument(
        "--people",
        choices=("eager", "paced"),
        default="eager",
        help="eager: each event as soon as it is due; paced: on the session's clock, "
        "each task taking kappa x its planned time",
    )
    ap.add_argument("--seed", type=int, default=0, help="seed of the paced people's kappas")
    ap.add_argument("--restart", action="store_true", help="measure restart time instead of the load")
    ap.add_argument("--events", type=int, default=10_000, help="stored events of the --restart session")
    args = ap.parse_args()
    if args.restart:
        return restart_table(args.events)
    table = Table(
        title=f"{args.sessions} concurrent console sessions on loopback (os.cpu_count() = {os.cpu_count()})"
    )
    for col in (
        "speed",
        "request",
        "count",
        "p50 ms",
        "p90 ms",
        "p99 ms",
        "max ms",
        "target p99",
        "finished",
    ):
        table.add_column(col)
    notes = []
    for speed in (float(v) for v in args.speeds.split(",")):
        load, server, client = os.getloadavg()[0], cpu(resource.RUSAGE_CHILDREN), cpu(resource.RUSAGE_SELF)
        paces = kappas(args.people, args.sessions, args.seed)
        finished, lat, wall = measure(speed, args.timeout, args.think, paces)
        server, client = cpu(resource.RUSAGE_CHILDREN) - server, cpu(resource.RUSAGE_SELF) - client
        new = "<= 100 ms" if speed <= 10 else "-"
        rows = (
            ("event -> answer (re-timed plan)", lat.answer, new),
            ("every event -> answer", lat.every, "-"),
            ("event -> solved re-plan", lat.solved, new),
            *((f"  of it: {name}", lat.stages.get(key, []), "-") for key, name in STAGES.items()),
            ("read state", lat.read, "<= 20 ms"),
            ("create a session", lat.create, "-"),
        )
        notes.append(
            f"{speed:g}x ({args.people} people, think {args.think:g} s): load average {load:.2f} before, "
            f"{os.getloadavg()[0]:.2f} after; "
            f"server CPU (with its workers) {server:.1f} s, client CPU {client:.1f} s in {wall:.0f} s, "
            f"client loop lag p99/max {1000 * pct(lat.client_lag, 99):.1f}/"
            f"{1000 * max(lat.client_lag, default=0):.0f} ms; "
            f"re-plans by trigger {dict(lat.triggers.most_common())}; "
            f"not solved within {SOLVE_WAIT:g} s: {lat.unsolved}; solved re-plans whose first "
            f"solve was dropped for a newer state: {lat.superseded}; answer p50/max ms by event: "
            + ", ".join(
                f"{k} {1000 * pct(v, 50):.0f}/{1000 * max(v):.0f}" for k, v in sorted(lat.by_type.items())
            )
        )
        for name, values, target in rows:
            table.add_row(
                f"{speed:g}x",
                name,
                str(len(values)),
                *(f"{1000 * pct(values, q):.1f}" for q in (50, 90, 99)),
                f"{1000 * max(values, default=0):.1f}",
                target,
                f"{finished}/{args.sessions} in {wall:.0f} s",
            )
    Console(width=160).print(table)
    for note in notes:
        print(note)


def restart_table(events: int) -> None:
    """Full replay against snapshot + tail, one session of `events` stored events."""
    from bench_restart import measure as restart

    rows = restart(events)
    title = f"Restart of one session with {events} stored events (os.cpu_count() = {os.cpu_count()})"
    table = Table(title=title)
    cols = ("rebuild", "events replayed", "seconds (median of 3)", "vs full replay", "target", "tasks done")
    for col in cols:
        table.add_column(col)
    full = rows[0]["seconds"]
    for row in rows:
        table.add_row(
            row["way"],
            str(row["replayed"]),
            f"{row['seconds']:.3f}",
            f"{row['seconds'] / full:.3f}x",
            "<= 1 s",
            str(row["done"]),
        )
    Console(width=160).print(table)
    print(f"taking the snapshot (pickling the session on the event loop): {rows[0]['snapshot_ms']:.0f} ms")


if __name__ == "__main__":
    main()
