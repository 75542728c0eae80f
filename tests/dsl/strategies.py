"""Hypothesis strategies for valid task graphs (shared by the DSL tests and benchmarks)."""

from __future__ import annotations

from hypothesis import strategies as st

from lfdc.dsl import entities as ent
from lfdc.dsl import goals
from lfdc.dsl.graph import Edge, Keypoint, Segment, TaskGraph


@st.composite
def task_graphs(draw: st.DrawFn, max_segments: int = 12) -> TaskGraph:
    """A task graph that must validate clean: references resolve, a role's segments are chained."""
    n_roles = draw(st.integers(1, 3))
    roles = []
    for i in range(n_roles):
        lo = draw(st.integers(1, 2))
        hi = draw(st.one_of(st.none(), st.integers(lo, 5)))
        roles.append(ent.Role(id=f"role_{i}", robots=ent.RobotCount(min=lo, max=hi)))
    objects = [
        ent.ObjectEntity(id=f"obj_{i}", kind="object") for i in range(draw(st.integers(0, 3)))
    ]
    zones = [ent.ZoneEntity(id=f"zone_{i}") for i in range(draw(st.integers(0, 2)))]
    n_kp = draw(st.integers(2, 8))
    gaps = draw(st.lists(st.integers(1, 60), min_size=n_kp - 1, max_size=n_kp - 1))
    frames = [0]
    for gap in gaps:
        frames.append(frames[-1] + gap)
    keypoints = [
        Keypoint(id=f"k{i}", frame=f, time_s=f / 30.0, type="boundary" if i == 0 else "robot_robot")
        for i, f in enumerate(frames)
    ]
    n_seg = draw(st.integers(1, max_segments))
    segments = []
    for i in range(n_seg):
        role = roles[draw(st.integers(0, n_roles - 1))].id
        a = draw(st.integers(0, n_kp - 2))
        b = draw(st.integers(a + 1, n_kp - 1))  # a segment ends at a later keypoint
        choices = ["ring", "retreat"] + (["contact"] if objects else [])
        kind = draw(st.sampled_from(choices))
        if kind == "ring":
            skill, goal = (
                "approach@1",
                goals.FormationRingGoal(
                    target=(objects[0].id if objects else roles[0].id),
                    radius_m=draw(st.floats(0.05, 0.3)),
                ),
            )
        elif kind == "contact":
            skill, goal = (
                "move_to_contact@1",
                goals.ContactGoal(
                    object=objects[draw(st.integers(0, len(objects) - 1))].id,
                    toward=zones[0].id if zones else None,
                ),
            )
        else:
            skill, goal = "retreat@1", goals.ClearanceGoal(reference="table", distance_m=0.1)
        segments.append(
            Segment(
                id=f"s{i}",
                roles=[role],
                label=skill.split("@")[0],
                skill=skill,
                start=f"k{a}",
                end=f"k{b}",
                goal=goal,
            )
        )
    edges = [Edge(source=f"s{i}", target=f"s{i + 1}") for i in range(n_seg - 1)]
    extra = draw(
        st.lists(st.tuples(st.integers(0, n_seg - 1), st.integers(0, n_seg - 1)), max_size=5)
    )
    edges += [Edge(source=f"s{i}", target=f"s{j}") for i, j in extra if i < j - 1]
    return TaskGraph(
        task="generated",
        entities=ent.Entities(roles=roles, objects=objects, zones=zones),
        keypoints=keypoints,
        segments=segments,
        edges=edges,
    )
