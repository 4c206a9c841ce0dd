"""A small directed graph for the hot paths (validation, bounds, list schedules, CP-SAT).

Importing networkx takes 0.1-0.25 s (2 cores, 2026), more than a kitchen plan's whole
solve, so `heron solve` of a small file does without it: what those paths need is a
topological order, predecessors, successors and reachability. The order is networkx's
(`topological_sort`: generation by generation, nodes and edges in insertion order), so
schedules built on it do not change. Modules that use more of networkx import it lazily.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator


class CycleError(ValueError):
    """The graph has a cycle, so it has no topological order."""


class Dag:
    """Nodes in insertion order; each node's successors and predecessors in edge order."""

    def __init__(self, nodes: Iterable[str] = (), edges: Iterable[tuple[str, str]] = ()) -> None:
        self._succ: dict[str, dict[str, None]] = {}
        self._pred: dict[str, dict[str, None]] = {}
        for n in nodes:
            self.add_node(n)
        for a, b in edges:
            self.add_edge(a, b)

    def add_node(self, n: str) -> None:
        if n not in self._succ:
            self._succ[n], self._pred[n] = {}, {}

    def add_edge(self, a: str, b: str) -> None:
        self.add_node(a)
        self.add_node(b)
        self._succ[a][b] = None
        self._pred[b][a] = None

    def __iter__(self) -> Iterator[str]:
        return iter(self._succ)

    def __len__(self) -> int:
        return len(self._succ)

    def successors(self, n: str) -> list[str]:
        return list(self._succ[n])

    def predecessors(self, n: str) -> list[str]:
        return list(self._pred[n])

    def topological_order(self) -> list[str]:
        """Every node after its predecessors, in networkx's order; CycleError on a cycle."""
        indegree = {n: len(p) for n, p in self._pred.items()}
        generation = [n for n, d in indegree.items() if d == 0]
        order: list[str] = []
        while generation:
            order += generation
            following = []
            for n in generation:
                for s in self._succ[n]:
                    indegree[s] -= 1
                    if indegree[s] == 0:
                        following.append(s)
            generation = following
        if len(order) < len(self._succ):
            raise CycleError("the graph has a cycle")
        return order

    def has_cycle(self) -> bool:
        try:
            self.topological_order()
        except CycleError:
            return True
        return False

    def descendants(self) -> dict[str, set[str]]:
        """Per node, every node reachable from it (its transitive closure)."""
        reach: dict[str, set[str]] = {}
        for n in reversed(self.topological_order()):
            below: set[str] = set()
            for s in self._succ[n]:
                below.add(s)
                below |= reach[s]
            reach[n] = below
        return reach


def find_cycle(nodes: list[str], edges: tuple[tuple[str, str], ...] | list[tuple[str, str]]) -> list[str]:
    """One cycle of the graph as a list of nodes (networkx's, for the error message), or []
    when it is acyclic (checked without networkx)."""
    if not Dag(nodes, edges).has_cycle():
        return []
    import networkx as nx

    g = nx.DiGraph()
    g.add_nodes_from(nodes)
    g.add_edges_from(edges)
    try:
        return [u for u, _ in nx.find_cycle(g)]
    except nx.NetworkXNoCycle:
        return []
