"""The instructions the console has decomposed, so one said again is not decomposed again.

Working out an instruction (`Session.work_out`) first decomposes it on its own, from the
kitchen's initial state (the goal it asks for, checked to be reachable), then merges that
goal with the session's state. The first part depends on the instruction, the kitchen,
the goal being changed and the decomposer only, and on a cache miss it is a run of the
task planner (tens of milliseconds while the person waits for the answer). The planner
workers each cache plans, but separately: the same instruction in another worker was
planned again. Here the server keeps each decomposition by that exact key, sends it with
the work, and the worker's session uses it only when asked for exactly that key
(`Remembered`); the merge with the state is always worked out. Only decomposers known to
be deterministic are remembered (the bundled recipe decomposer, by its settings): an
LLM's answer is asked for every time.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

from heron.decompose import Decomposer
from heron.decompose.recipes import RecipeDecomposer
from heron.scene import Scene
from heron.server.workers import scene_digest
from heron.session import Session
from heron.tasks import GoalSpec, TaskGraph

#: Decompositions kept (the oldest is forgotten first).
KEPT = 256

_KNOWN: OrderedDict[tuple, TaskGraph] = OrderedDict()


def decomposition_key(session: Session, text: str) -> tuple | None:
    """What the decomposition of `text` in `session` depends on, or None when its decomposer
    may answer differently for the same input (nothing is remembered then)."""
    decomposer = session.decomposer
    if type(decomposer) is not RecipeDecomposer:
        return None
    return ("recipes", decomposer.work_area, scene_digest(session.scene), text, session.graph.goal)


def known(key: tuple | None) -> TaskGraph | None:
    """The decomposition kept for `key`, if any."""
    if key is None or key not in _KNOWN:
        return None
    _KNOWN.move_to_end(key)
    return _KNOWN[key]


def remember(key: tuple | None, graph: TaskGraph | None) -> None:
    """Keep `graph` as the decomposition for `key` (bounded)."""
    if key is None or graph is None:
        return
    _KNOWN[key] = graph
    _KNOWN.move_to_end(key)
    while len(_KNOWN) > KEPT:
        _KNOWN.popitem(last=False)


def forget() -> None:
    """Forget every kept decomposition (tests that time or count cold work)."""
    _KNOWN.clear()


@dataclass
class Remembered:
    """A session's decomposer that answers one request, (`text`, `scene`, `current`), with
    the graph `graph` kept for it, and any other by asking `inner`; `made` is what `inner`
    answered for that request (for the server to keep)."""

    inner: Decomposer
    scene: Scene
    text: str
    current: GoalSpec | None
    graph: TaskGraph | None
    made: TaskGraph | None = None

    def decompose(self, utterance: str, scene: Scene, current: GoalSpec | None = None) -> TaskGraph:
        asked = utterance == self.text and scene is self.scene and current == self.current
        if asked and self.graph is not None:
            return self.graph
        graph = self.inner.decompose(utterance, scene, current)
        if asked:
            self.made = graph
        return graph
