"""Decomposers: from an utterance and a scene to a grounded, reduced task graph."""

from __future__ import annotations

from typing import Protocol

from heron.scene import Scene
from heron.tasks import TaskGraph


class Decomposer(Protocol):
    """Anything that turns what a person says into a task graph for a scene."""

    def decompose(self, utterance: str, scene: Scene) -> TaskGraph: ...
