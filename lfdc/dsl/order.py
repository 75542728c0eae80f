"""The order the ``order`` edges put segments in: cycles, a topological order, reachability.

``lfdc validate`` answers in a fraction of a second, and importing networkx alone costs a
fifth of that, so these checks use the standard library's :mod:`graphlib` (cycles) and one
reachability table for the whole graph; the runtime and the drawing use networkx
(:func:`lfdc.dsl.checks.order_graph`).
"""

from __future__ import annotations

import graphlib
import heapq
from collections.abc import Iterable


class SegmentOrder:
    """The arcs between segments (self-loops and unknown ends left out by the caller)."""

    def __init__(self, nodes: Iterable[str], arcs: Iterable[tuple[str, str]]) -> None:
        self.nodes = list(dict.fromkeys(nodes))
        self.successors: dict[str, list[str]] = {n: [] for n in self.nodes}
        for source, target in dict.fromkeys(arcs):
            self.successors[source].append(target)
        self._reach: dict[str, int] | None = None
        self._bit = {n: 1 << i for i, n in enumerate(self.nodes)}

    def cycle(self) -> list[str] | None:
        """The nodes of one cycle in arc order (first not repeated), or None for a DAG."""
        sorter: graphlib.TopologicalSorter[str] = graphlib.TopologicalSorter()
        for node in self.nodes:
            sorter.add(node)
        for source, targets in self.successors.items():
            for target in targets:
                sorter.add(target, source)
        try:
            sorter.prepare()
        except graphlib.CycleError as exc:
            return list(exc.args[1][:-1])
        return None

    def topological(self, rank: dict[str, int]) -> list[str]:
        """Kahn's order, taking the lowest ``rank`` first among ready nodes (a DAG only)."""
        indegree = dict.fromkeys(self.nodes, 0)
        for targets in self.successors.values():
            for target in targets:
                indegree[target] += 1
        ready = [(rank[n], n) for n, d in indegree.items() if d == 0]
        heapq.heapify(ready)
        order = []
        while ready:
            _, node = heapq.heappop(ready)
            order.append(node)
            for target in self.successors[node]:
                indegree[target] -= 1
                if indegree[target] == 0:
                    heapq.heappush(ready, (rank[target], target))
        return order

    def has_path(self, source: str, target: str) -> bool:
        """Whether arcs lead from ``source`` to ``target`` (a node reaches itself; a DAG only)."""
        if self._reach is None:  # every node's descendants as one integer's bits, built once
            self._reach = {}
            for node in reversed(self.topological({n: i for i, n in enumerate(self.nodes)})):
                bits = self._bit[node]
                for successor in self.successors[node]:
                    bits |= self._reach[successor]
                self._reach[node] = bits
        return bool(self._reach[source] & self._bit[target])
