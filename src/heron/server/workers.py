"""The console's worker processes, and how a kitchen crosses to them once, not per call.

`Solvers` runs functions in worker processes (CP-SAT re-plans, new sessions, goal
changes), so the server's interpreter only answers requests. Everything a call sends or
returns is pickled; a session holds its kitchen (`Scene`, about 25 KB, thousands of
objects), so it would be pickled and rebuilt on every call, and a worker would meet a new
kitchen object each time: its per-kitchen caches (navigation grid, planner state key,
estimates) would never hit. Instead a kitchen is pickled once per process and sent as
those bytes with a digest of them (`_reduce_scene`); the other side rebuilds it only the
first time it sees the digest and hands out the same object after that (`_shared_scene`).
The bytes are those of the kitchen itself, so a digest always stands for the same
content. A physics estimator with the bundled tables crosses as its work area only
(`_reduce_estimator`), so the worker's estimator has its own parsed tables and its
remembered estimates hit. Snapshots use plain pickle and are unaffected.
"""

from __future__ import annotations

import asyncio
import contextlib
import hashlib
import logging
import os
import pickle
import shutil
import signal
import tempfile
import threading
import time
from collections import Counter, OrderedDict, deque
from collections.abc import AsyncIterator, Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import AbstractAsyncContextManager
from dataclasses import dataclass
from multiprocessing.reduction import ForkingPickler
from typing import Any, Generic, TypeVar

from heron.data_tables import data_table
from heron.estimate.physics import PhysicsEstimator
from heron.problem import Problem, Schedule
from heron.scene import Scene
from heron.session import SessionConfig, solve_for

T = TypeVar("T")
log = logging.getLogger(__name__)
#: How much lower the solver workers' CPU priority is than the server's (reads first).
#: +15, not +5: two busy solvers (two CP-SAT threads each) at +5 took enough of two shared
#: cores to double the answers' and reads' p99 (bench_console, back to back at load 4-5),
#: and the solved re-plans came no later at +15.
WORKER_NICENESS = 15
#: Kitchens kept per process, by digest (and their bytes, by object).
SHARED_SCENES = 64

_BY_DIGEST: OrderedDict[str, Scene] = OrderedDict()
_BYTES: OrderedDict[int, tuple[Scene, str, bytes]] = OrderedDict()
_LOCK = threading.Lock()  # the server pickles in the pool's threads and unpickles in another


def _keep(scene: Scene, digest: str, blob: bytes) -> None:
    """Remember `scene` both ways (bounded: the oldest kitchens are forgotten first)."""
    with _LOCK:
        _BY_DIGEST[digest] = scene
        _BYTES[id(scene)] = (scene, digest, blob)  # the reference keeps the id from being reused
        while len(_BY_DIGEST) > SHARED_SCENES:
            _BY_DIGEST.popitem(last=False)
        while len(_BYTES) > SHARED_SCENES:
            _BYTES.popitem(last=False)


def _reduce_scene(scene: Scene) -> tuple[Callable[[str, bytes], Scene], tuple[str, bytes]]:
    """How a kitchen is sent to (or from) a worker: its bytes, pickled once per process."""
    hit = _BYTES.get(id(scene))
    if hit is None or hit[0] is not scene:
        blob = pickle.dumps(scene, protocol=pickle.HIGHEST_PROTOCOL)
        hit = (scene, hashlib.sha1(blob).hexdigest(), blob)
        _keep(*hit)
    return _shared_scene, (hit[1], hit[2])


def scene_digest(scene: Scene) -> str:
    """The digest `scene` is sent under: of its pickled bytes, so the same digest means the
    same kitchen (computed once per kitchen object)."""
    return _reduce_scene(scene)[1][0]


def _shared_scene(digest: str, blob: bytes) -> Scene:
    """The kitchen with these bytes: rebuilt the first time, the same object after that."""
    scene = _BY_DIGEST.get(digest)
    if scene is None:
        scene = pickle.loads(blob)
        _keep(scene, digest, blob)
    return scene


ForkingPickler.register(Scene, _reduce_scene)


def _reduce_estimator(estimator: PhysicsEstimator) -> tuple[Callable[..., PhysicsEstimator], tuple]:
    """How a physics estimator crosses to a worker: with the bundled tables, by name only.

    Its estimates are remembered only while its tables are the process's own parsed
    `physics.yaml` (the same object); a pickled copy of them never was, so every goal
    change a worker worked out estimated its plan again (half of the work on a cache hit)."""
    if estimator.tables is data_table("physics.yaml"):
        return PhysicsEstimator, (estimator.work_area,)
    return PhysicsEstimator, (estimator.work_area, estimator.tables)


ForkingPickler.register(PhysicsEstimator, _reduce_estimator)


def _worker_init(parent: int, niceness: int) -> None:
    """In each worker process: end with the server, even after a kill -9 of it (the fork
    inherits uvicorn's signal handlers, which would keep an orphan alive)."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(OSError):  # solves yield the CPU to the server's event loop
        os.nice(niceness)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, daemon=True).start()


#: The warm-up: the console's default kitchen and goal, and a goal change in it.
WARM_UP = {"scene": "FloorPlan1", "goal": "make a salad", "change": "make a salad without lettuce"}


def warm_up_planning() -> None:
    """Make a session of the default kitchen and goal and work out a goal change in it,
    once, then forget what was planned: worker processes forked after this inherit the
    code it ran (imports, first-use tables: about a second, several on a busy machine, on
    a worker's first new session or goal change while requests wait for it) and the
    kitchen, kept by digest (`_reduce_scene`), so their first session of it unpickles
    none (the first goal change in each planner worker took 90 ms of CPU, 210-260 ms at
    load 3, against 4-30 ms for the later ones)."""
    from heron.decompose.planner import clear_caches
    from heron.events import Utterance
    from heron.server.live import new_session

    try:
        session = new_session({"scene": WARM_UP["scene"], "goal": WARM_UP["goal"]})
        _reduce_scene(session.scene)
        session.work_out(Utterance(t=0.0, text=WARM_UP["change"]))
    except Exception as exc:  # a warm-up must never keep the server from starting
        log.warning("the task planner could not be warmed up (%s: %s)", type(exc).__name__, exc)
    clear_caches()


def share_plans() -> str:
    """Start sharing solved planning problems between the server and the workers it forks
    from now on (`heron.decompose.shared_plans`), in a new private directory; returns it."""
    from heron.decompose import planner

    folder = tempfile.mkdtemp(prefix="heron-plans-")
    planner.share_plans(os.path.join(folder, "plans.db"))
    return folder


def stop_sharing_plans(folder: str) -> None:
    """Stop sharing (if this server still is) and remove the shared file."""
    from heron.decompose import planner

    path = planner.shared_plans_path()
    if path is not None and os.path.dirname(path) == folder:
        planner.share_plans(None)
    shutil.rmtree(folder, ignore_errors=True)


def _warm() -> int:
    """Run in each worker once, so the first real solve does not pay for the imports."""
    return os.getpid()


@dataclass
class Timed(Generic[T]):
    """A worker's answer with the wall and CPU seconds it took in the worker (`timed`)."""

    value: T
    wall: float
    cpu: float


def timed(fn: Callable[..., T], *args: Any) -> Timed[T]:
    """In a worker: `fn(*args)` and how long it took there (what a re-plan's timing reports)."""
    wall, cpu = time.perf_counter(), time.process_time()
    value = fn(*args)
    return Timed(value, time.perf_counter() - wall, time.process_time() - cpu)


class Turns:
    """`size` turns at the workers, each held while its caller builds and runs one piece of
    work, so the pool's queue never holds more than there are turns. Each kind waits in
    order of asking; a new session (`kind="session"`) holds at most `size // 2` turns (at
    least one) and takes a turn that frees up first, a re-plan any other. Before this, new
    sessions went straight to the pool's queue: fifty created at once (bench_console) made
    every re-plan of the first ones wait seconds behind the other builds. With one turn
    for each kind neither waits behind a queue of the other."""

    def __init__(self, size: int) -> None:
        self.size, self.for_sessions = size, max(1, size // 2)
        self.held: Counter[str] = Counter()
        self.waiting: dict[str, deque[asyncio.Future[None]]] = {"session": deque(), "solve": deque()}

    def _free(self, kind: str) -> bool:
        room = self.held.total() < self.size
        return room and (kind != "session" or self.held["session"] < self.for_sessions)

    def _hand_out(self) -> None:
        """Give freed turns to the waiters next in line: a new session first, if it may."""
        for kind in ("session", "solve"):
            queue = self.waiting[kind]
            while queue and self._free(kind):
                fut = queue.popleft()
                if not fut.done():
                    self.held[kind] += 1
                    fut.set_result(None)

    @contextlib.asynccontextmanager
    async def __call__(self, kind: str = "solve") -> AsyncIterator[None]:
        if self._free(kind) and not self.waiting[kind]:
            self.held[kind] += 1
        else:
            fut = asyncio.get_running_loop().create_future()
            self.waiting[kind].append(fut)
            try:
                await fut
            except asyncio.CancelledError:
                if fut.done() and not fut.cancelled():  # handed a turn, then cancelled: pass it on
                    self.held[kind] -= 1
                    self._hand_out()
                raise
        try:
            yield
        finally:
            self.held[kind] -= 1
            self._hand_out()


class Solvers:
    """Worker processes that run work off the event loop (one per core by default)."""

    def __init__(self, workers: int | None = None, niceness: int = WORKER_NICENESS) -> None:
        self.workers = max(1, workers or os.cpu_count() or 1)
        self.niceness = niceness
        self._pool: ProcessPoolExecutor | None = None
        self._turns: tuple[asyncio.AbstractEventLoop, Turns] | None = None

    def turn(self, kind: str = "solve") -> AbstractAsyncContextManager[None]:
        """One of `workers` turns (`async with`), taken in order of asking within a kind
        ("solve": a re-plan, "session": a new session; `Turns`): a caller that builds its
        work only once it holds one builds it from the newest state, when a worker is free
        for it, not all at once."""
        loop = asyncio.get_running_loop()
        if self._turns is None or self._turns[0] is not loop:
            self._turns = (loop, Turns(self.workers))
        return self._turns[1](kind)

    def _get(self) -> ProcessPoolExecutor:
        if self._pool is None:
            args = (os.getpid(), self.niceness)
            self._pool = ProcessPoolExecutor(self.workers, initializer=_worker_init, initargs=args)
        return self._pool

    def warm(self) -> None:
        """Start the workers now (the first solve would otherwise wait for them)."""
        for f in [self._get().submit(_warm) for _ in range(self.workers)]:
            f.result()

    async def solve(self, config: SessionConfig, problem: Problem, hint: Schedule | None) -> Timed[Schedule]:
        """One re-plan in a worker (`solve_for`), with the seconds it took there."""
        return await self.run(timed, solve_for, config, problem, hint)

    async def run(self, fn: Callable[..., T], *args: Any) -> T:
        """`fn(*args)` in a worker process. When the workers die (killed, out of memory) it
        is run once more in fresh ones; BrokenProcessPool if those die too."""
        try:
            return await self._once(fn, *args)
        except BrokenProcessPool:
            return await self._once(fn, *args)

    async def _once(self, fn: Callable[..., T], *args: Any) -> T:
        """`fn(*args)` in the current workers; once they are broken, the next call starts fresh ones."""
        pool = self._get()
        try:
            return await asyncio.get_running_loop().run_in_executor(pool, fn, *args)
        except BrokenProcessPool:
            if self._pool is pool:
                self._pool = None
            raise

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(cancel_futures=True)
            self._pool = None
