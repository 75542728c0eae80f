"""Semantic checks of a task graph, beyond what its schema can say.

Every check yields :class:`Problem` s located by a path into the task file (the same paths
pydantic uses), so the caller can place each one at its YAML line. The graph checks
(:mod:`lfdc.dsl.order`): ordering edges must form a DAG, and the segments a role runs must
be totally ordered by it (a robot cannot run two skills at once).
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from collections.abc import Iterable, Iterator, Sequence
from typing import TYPE_CHECKING

from lfdc.dsl import entities as ent
from lfdc.dsl.diagnostics import Loc, Problem
from lfdc.dsl.goals import goal_references
from lfdc.dsl.graph import Keypoint, Segment, TaskGraph
from lfdc.dsl.order import SegmentOrder
from lfdc.dsl.sanity import sanity_problems
from lfdc.errors import UnknownSkillError
from lfdc.skills_lib.registry import SkillRegistry
from lfdc.suggest import did_you_mean

if TYPE_CHECKING:
    import networkx as nx

# Which kinds of entity each goal field may name.
_GOAL_FIELD_KINDS: dict[str, frozenset[str]] = {
    "reference": frozenset({"object", "zone", "role", "frame", "table"}),
    "target": frozenset({"object", "zone", "role"}),
    "leader": frozenset({"object", "role"}),
    "object": frozenset({"object"}),
    "toward": frozenset({"object", "zone", "frame", "table"}),
    "zones": frozenset({"zone"}),
}


def check_task(task: TaskGraph, registry: SkillRegistry) -> list[Problem]:
    """Every semantic problem of ``task``, in file order."""
    problems: list[Problem] = []
    checks = (_family, _duplicate_ids, _references, _keypoint_order, _skills, _capabilities, _graph)
    for check in checks:
        problems.extend(check(task, registry))
    problems.extend(sanity_problems(task))
    return problems


def _family(task: TaskGraph, _: SkillRegistry) -> Iterator[Problem]:
    if task.family is None:
        return
    from lfdc.sim.families import FAMILIES  # the simulator's families, as `lfdc eval` has them

    if task.family not in FAMILIES:
        yield Problem(("family",), _unknown("task family", task.family, FAMILIES.names()))


def _capabilities(task: TaskGraph, _: SkillRegistry) -> Iterator[Problem]:
    """A segment whose goal the runtime cannot execute yet: `lfdc run` would refuse it."""
    from lfdc.runtime.capabilities import EXECUTABLE_GOAL_TYPES

    for i, seg in enumerate(task.segments):
        if seg.goal.type not in EXECUTABLE_GOAL_TYPES:
            yield Problem(
                ("segments", i, "goal"),
                f"the runtime cannot execute '{seg.goal.type}' goals yet "
                f"(it executes: {', '.join(sorted(EXECUTABLE_GOAL_TYPES))})",
            )


def _duplicate_ids(task: TaskGraph, _: SkillRegistry) -> Iterator[Problem]:
    seen: dict[str, str] = {"table": "the built-in table frame"}
    groups: list[
        tuple[str, Sequence[ent.Role | ent.ObjectEntity | ent.ZoneEntity | ent.ReferenceFrame]]
    ] = [
        ("entities.roles", task.entities.roles),
        ("entities.objects", task.entities.objects),
        ("entities.zones", task.entities.zones),
        ("entities.frames", task.entities.frames),
    ]
    for prefix, items in groups:
        for i, item in enumerate(items):
            where = f"{prefix}[{i}]"
            if item.id in seen:
                yield Problem(
                    _loc(prefix, i, "id"), f"duplicate entity id '{item.id}' (also {seen[item.id]})"
                )
            else:
                seen[item.id] = where
    numbered: list[tuple[str, Sequence[Keypoint | Segment]]] = [
        ("keypoints", task.keypoints),
        ("segments", task.segments),
    ]
    for name, things in numbered:
        first: dict[str, int] = {}
        for i, thing in enumerate(things):
            if thing.id in first:
                yield Problem(
                    (name, i, "id"),
                    f"duplicate {name[:-1]} id '{thing.id}' (also {name}[{first[thing.id]}])",
                )
            else:
                first[thing.id] = i


def _loc(prefix: str, *rest: int | str) -> Loc:
    return (*prefix.split("."), *rest)


def _unknown(kind: str, name: str, known: Iterable[str]) -> str:
    return f"unknown {kind} '{name}'{did_you_mean(name, list(known))}"


def _references(task: TaskGraph, _: SkillRegistry) -> Iterator[Problem]:
    entity_kinds = task.entities.ids()
    roles = {r.id for r in task.entities.roles}
    keypoints = {k.id for k in task.keypoints}
    segments = {s.id for s in task.segments}
    for i, frame in enumerate(task.entities.frames):
        if frame.attached_to is not None and frame.attached_to not in entity_kinds:
            yield Problem(
                ("entities", "frames", i, "attached_to"),
                _unknown("entity", frame.attached_to, entity_kinds),
            )
    for i, kp in enumerate(task.keypoints):
        for j, name in enumerate(kp.participants):
            if name not in entity_kinds:
                yield Problem(
                    ("keypoints", i, "participants", j), _unknown("entity", name, entity_kinds)
                )
        for j, feat in enumerate(kp.features):
            if feat.role is not None and feat.role not in roles:
                yield Problem(
                    ("keypoints", i, "features", j, "role"),
                    _unknown("role", feat.role, sorted(roles)),
                )
            if feat.object is not None and feat.object not in entity_kinds:
                yield Problem(
                    ("keypoints", i, "features", j, "object"),
                    _unknown("entity", feat.object, entity_kinds),
                )
    for i, seg in enumerate(task.segments):
        for j, role in enumerate(seg.roles):
            if role not in roles:
                yield Problem(("segments", i, "roles", j), _unknown("role", role, sorted(roles)))
        for end in ("start", "end"):
            name = getattr(seg, end)
            if name not in keypoints:
                yield Problem(("segments", i, end), _unknown("keypoint", name, sorted(keypoints)))
        for field, name in goal_references(seg.goal):
            kind = entity_kinds.get(name)
            if kind is None:
                yield Problem(
                    ("segments", i, "goal", field), _unknown("entity", name, entity_kinds)
                )
            elif kind not in _GOAL_FIELD_KINDS[field]:
                allowed = " or ".join(sorted(_GOAL_FIELD_KINDS[field]))
                yield Problem(
                    ("segments", i, "goal", field),
                    f"'{name}' is a {kind}, {seg.goal.type} needs {allowed} here",
                )
    for i, edge in enumerate(task.edges):
        for end in ("source", "target"):
            name = getattr(edge, end)
            if name not in segments:
                yield Problem(("edges", i, end), _unknown("segment", name, sorted(segments)))
        if edge.at is not None and edge.at not in keypoints:
            yield Problem(("edges", i, "at"), _unknown("keypoint", edge.at, sorted(keypoints)))
        if edge.source == edge.target:
            yield Problem(("edges", i, "target"), f"edge from segment '{edge.source}' to itself")
    for i, spec in enumerate(task.learn):
        for j, name in enumerate(spec.segments):
            if name not in segments:
                yield Problem(
                    ("learn", i, "segments", j), _unknown("segment", name, sorted(segments))
                )
        for j, name in enumerate(spec.reward.keypoints):
            if name not in keypoints:
                yield Problem(
                    ("learn", i, "reward", "keypoints", j),
                    _unknown("keypoint", name, sorted(keypoints)),
                )


def _keypoint_order(task: TaskGraph, _: SkillRegistry) -> Iterator[Problem]:
    fps = task.source.fps if task.source else None
    for i in range(1, len(task.keypoints)):
        prev, kp = task.keypoints[i - 1], task.keypoints[i]
        if kp.frame < prev.frame or kp.time_s < prev.time_s:
            yield Problem(
                ("keypoints", i, "frame"),
                f"keypoint '{kp.id}' (frame {kp.frame}) comes before '{prev.id}' (frame {prev.frame}): keypoints must be in time order",
            )
    if fps:
        for i, kp in enumerate(task.keypoints):
            if abs(kp.time_s - kp.frame / fps) > 1.0 / fps:
                yield Problem(
                    ("keypoints", i, "time_s"),
                    f"time_s {kp.time_s} does not match frame {kp.frame} at {fps:g} fps ({kp.frame / fps:.3f} s)",
                )
    frame_of = {k.id: k.frame for k in task.keypoints}
    for i, seg in enumerate(task.segments):
        if (
            seg.start in frame_of
            and seg.end in frame_of
            and frame_of[seg.end] < frame_of[seg.start]
        ):
            yield Problem(
                ("segments", i, "end"),
                f"segment '{seg.id}' ends (keypoint '{seg.end}') before it starts (keypoint '{seg.start}')",
            )


def _role_robot_range(task: TaskGraph, role_ids: list[str]) -> tuple[int, int | None] | None:
    """Fewest and most robots the roles can field (None when a role is unknown)."""
    by_id = {r.id: r for r in task.entities.roles}
    lo: int = 0
    hi: int | None = 0
    for rid in dict.fromkeys(role_ids):
        role = by_id.get(rid)
        if role is None:
            return None
        lo += role.robots.min
        hi = None if hi is None or role.robots.max is None else hi + role.robots.max
    return lo, hi


def resolve_skill(ref: str, registry: SkillRegistry) -> str | None:
    """The ``name@version`` a segment's skill means (a bare name: the newest registered
    version), or None when the registry has no such skill."""
    try:
        return registry.resolve(ref)
    except UnknownSkillError:
        return None


def bare_skill_resolutions(task: TaskGraph, registry: SkillRegistry) -> list[tuple[str, str, str]]:
    """(segment id, bare name, the ``name@version`` it resolves to) for every segment that
    names its skill without a version: ``lfdc validate`` says which version will run."""
    found = []
    for seg in task.segments:
        if "@" not in seg.skill:
            ref = resolve_skill(seg.skill, registry)
            if ref is not None:
                found.append((seg.id, seg.skill, ref))
    return found


def _skills(task: TaskGraph, registry: SkillRegistry) -> Iterator[Problem]:
    to_learn = {spec.skill: spec for spec in task.learn}
    names_to_learn = {ref.split("@", 1)[0] for ref in to_learn}
    kinds = task.entities.ids()
    learned_segments = {name for spec in task.learn for name in spec.segments}
    for i, seg in enumerate(task.segments):
        bare = "@" not in seg.skill
        ref = resolve_skill(seg.skill, registry)
        if seg.skill in to_learn or (bare and ref is None and seg.skill in names_to_learn):
            if seg.id not in learned_segments:
                yield Problem(
                    ("segments", i, "skill"),
                    f"skill '{seg.skill}' is to be learned but learn does not list segment '{seg.id}'",
                )
            continue
        if ref is None:
            hint = (
                did_you_mean(seg.skill, sorted({spec.name for spec in registry}))
                if bare
                else registry.suggestion(seg.skill)
            )
            yield Problem(
                ("segments", i, "skill"),
                f"unknown skill '{seg.skill}'{hint}; add it to the library or to learn:",
            )
            continue
        robots = _role_robot_range(task, seg.roles)
        if robots is None:
            continue  # already reported as an unknown role
        spec = registry.get(ref)
        for message in spec.signature_problems(seg.goal.type, *robots):
            yield Problem(("segments", i, "skill"), message)
        for _, name in goal_references(seg.goal):
            kind = kinds.get(name)
            problem = spec.entity_problem(name, kind) if kind is not None else None
            if problem is not None:
                yield Problem(("segments", i, "skill"), problem)


def order_graph(task: TaskGraph) -> nx.DiGraph:
    """Segments as nodes, ``order`` edges as arcs (``sync`` edges kept as attributes)."""
    import networkx as nx

    graph = nx.DiGraph()
    graph.add_nodes_from(s.id for s in task.segments)
    for edge in task.edges:
        if edge.kind == "order":
            graph.add_edge(edge.source, edge.target)
    return graph


def _graph(task: TaskGraph, _: SkillRegistry) -> Iterator[Problem]:
    segments = {s.id for s in task.segments}
    arcs = [
        (e.source, e.target)
        for e in task.edges
        if e.kind == "order" and e.source != e.target  # a self-loop: reported by _references
        and e.source in segments and e.target in segments
    ]  # fmt: skip
    graph = SegmentOrder((s.id for s in task.segments), arcs)
    seg_index = {s.id: i for i, s in enumerate(task.segments)}
    edge_index = {(e.source, e.target): i for i, e in enumerate(task.edges) if e.kind == "order"}
    cycle = graph.cycle()
    if cycle:
        nodes: list[str] = cycle
        # Name the cycle from its segment that comes first in the file, and point at the edge
        # that closes it, so the message does not depend on traversal order.
        first = min(range(len(nodes)), key=lambda i: seg_index.get(nodes[i], 0))
        nodes = nodes[first:] + nodes[:first]
        names = " -> ".join([*nodes, nodes[0]])
        yield Problem(
            ("edges", edge_index.get((nodes[-1], nodes[0]), 0)),
            f"ordering edges form a cycle: {names}",
        )
        return
    # A role's segments must be totally ordered: consecutive ones in a topological order must be
    # connected by a path (reachability is transitive, so that covers every pair).
    topo = graph.topological(seg_index)
    position = {node: i for i, node in enumerate(topo)}
    by_role: dict[str, list[str]] = defaultdict(list)
    for seg in task.segments:
        for role in dict.fromkeys(seg.roles):
            if seg.id in position:
                by_role[role].append(seg.id)
    reported: set[frozenset[str]] = set()
    for role, role_segments in by_role.items():
        ordered = sorted(dict.fromkeys(role_segments), key=position.__getitem__)
        for a, b in itertools.pairwise(ordered):
            if not graph.has_path(a, b) and frozenset((a, b)) not in reported:
                reported.add(frozenset((a, b)))
                yield Problem(
                    ("segments", seg_index[b], "roles"),
                    f"role '{role}' would run segments '{a}' and '{b}' at once: add an order edge between them",
                )
    for i, edge in enumerate(task.edges):
        if edge.kind != "sync" or edge.source not in segments or edge.target not in segments:
            continue
        if graph.has_path(edge.source, edge.target) or graph.has_path(edge.target, edge.source):
            yield Problem(
                ("edges", i, "kind"),
                f"segments '{edge.source}' and '{edge.target}' are ordered, they cannot also start together",
            )
