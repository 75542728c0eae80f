"""Draw a task's segment graph to a PNG (``lfdc inspect --graph``)."""

from __future__ import annotations

import os
from pathlib import Path

import networkx as nx

from lfdc.dsl.checks import order_graph
from lfdc.dsl.graph import TaskGraph
from lfdc.files import atomic_write_bytes


def _layers(graph: nx.DiGraph) -> dict[str, tuple[float, float]]:
    """Left-to-right by longest path from a source; rows inside a layer."""
    depth: dict[str, int] = {}
    for node in nx.topological_sort(graph):
        preds = list(graph.predecessors(node))
        depth[node] = 1 + max(depth[p] for p in preds) if preds else 0
    rows: dict[int, int] = {}
    pos = {}
    for node in graph:
        d = depth[node]
        pos[node] = (float(d), -float(rows.get(d, 0)))
        rows[d] = rows.get(d, 0) + 1
    return pos


def draw_task_graph(task: TaskGraph, path: str | os.PathLike[str]) -> Path:
    """Segments as boxes coloured by skill, order edges as arrows, sync edges dashed."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    graph = order_graph(task)
    pos = _layers(graph)
    skills = sorted({s.skill for s in task.segments})
    cmap = plt.get_cmap("tab10")
    colour_of = {skill: cmap(i % 10) for i, skill in enumerate(skills)}
    seg_by_id = {s.id: s for s in task.segments}
    width = max(6.0, 1.8 * (1 + max((p[0] for p in pos.values()), default=0)))
    height = max(3.0, 0.9 * (1 + max((-p[1] for p in pos.values()), default=0)))
    fig, ax = plt.subplots(figsize=(width, height))
    nx.draw_networkx_edges(graph, pos, ax=ax, arrows=True, arrowsize=12, node_size=1800)
    sync = [
        (e.source, e.target)
        for e in task.edges
        if e.kind == "sync" and e.source in pos and e.target in pos
    ]
    nx.draw_networkx_edges(
        nx.Graph(sync), pos, edgelist=sync, ax=ax, style="dashed", edge_color="grey"
    )
    nx.draw_networkx_nodes(
        graph,
        pos,
        ax=ax,
        node_shape="s",
        node_size=1800,
        node_color=[colour_of[seg_by_id[n].skill] for n in graph],
    )
    labels = {n: f"{n}\n{','.join(seg_by_id[n].roles)}" for n in graph}
    nx.draw_networkx_labels(graph, pos, labels=labels, ax=ax, font_size=7)
    handles = [plt.Line2D([], [], marker="s", ls="", color=colour_of[s], label=s) for s in skills]
    ax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)
    ax.set_title(task.task)
    ax.axis("off")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return Path(path)
