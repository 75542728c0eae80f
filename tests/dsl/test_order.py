"""The validator's segment order agrees with networkx on every graph hypothesis draws."""

from __future__ import annotations

import networkx as nx
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdc.dsl.order import SegmentOrder

GRAPHS = st.integers(1, 9).flatmap(
    lambda n: st.tuples(
        st.just([f"s{i}" for i in range(n)]),
        st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=20),
    )
)


@settings(max_examples=300, deadline=None)
@given(graph=GRAPHS, acyclic=st.booleans())
def test_cycles_order_and_paths_match_networkx(
    graph: tuple[list[str], list[tuple[int, int]]], acyclic: bool
) -> None:
    nodes, pairs = graph
    arcs = [(nodes[a], nodes[b]) for a, b in pairs if a != b and (a < b or not acyclic)]
    order = SegmentOrder(nodes, arcs)
    reference = nx.DiGraph()
    reference.add_nodes_from(nodes)
    reference.add_edges_from(arcs)
    cycle = order.cycle()
    assert (cycle is None) == nx.is_directed_acyclic_graph(reference)
    if cycle is not None:  # a real cycle, arc by arc
        assert all(
            reference.has_edge(u, v) for u, v in zip(cycle, [*cycle[1:], cycle[0]], strict=True)
        )
        return
    rank = {n: i for i, n in enumerate(nodes)}
    assert order.topological(rank) == list(
        nx.lexicographical_topological_sort(reference, key=rank.__getitem__)
    )
    for a in nodes:
        for b in nodes:
            assert order.has_path(a, b) == nx.has_path(reference, a, b), (a, b)
