"""The small graph of the hot paths agrees with networkx (order, closure, cycles)."""

from __future__ import annotations

import networkx as nx
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heron.dag import CycleError, Dag


@st.composite
def dags(draw: st.DrawFn) -> tuple[list[str], list[tuple[str, str]]]:
    n = draw(st.integers(0, 12))
    nodes = [f"n{i}" for i in draw(st.permutations(range(n)))]
    edges = [(nodes[i], nodes[j]) for j in range(n) for i in range(j) if draw(st.integers(0, 3)) == 0]
    return nodes, draw(st.permutations(edges))


@settings(max_examples=200, deadline=None, derandomize=True)
@given(dags())
def test_order_and_closure_are_networkxs(graph):
    nodes, edges = graph
    g = nx.DiGraph()
    g.add_nodes_from(nodes)
    g.add_edges_from(edges)
    d = Dag(nodes, edges)
    assert d.topological_order() == list(nx.topological_sort(g))  # the same order, not just a valid one
    closure = nx.transitive_closure_dag(g)
    assert d.descendants() == {n: set(closure.successors(n)) for n in nodes}
    assert all(d.predecessors(n) == list(g.predecessors(n)) for n in nodes)


def test_a_cycle_has_no_order():
    d = Dag(["a", "b", "c"], [("a", "b"), ("b", "c"), ("c", "b")])
    assert d.has_cycle()
    with pytest.raises(CycleError):
        d.topological_order()
    assert not Dag(["a", "b"], [("a", "b")]).has_cycle()
