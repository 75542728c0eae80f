"""Compiling a colour-sorting demo: each object's push is the transport pattern, and the task
refers to a stored transport skill that pushes as the demo did, so nothing is left to learn."""

from __future__ import annotations

import itertools
from collections.abc import Callable
from pathlib import Path

import networkx as nx
import numpy as np

from lfdc.compiler.compile import compile_tracks, compile_video
from lfdc.compiler.vision.profile import default_profile
from lfdc.dsl.checks import check_task, order_graph
from lfdc.dsl.header import CompileSettings
from lfdc.skills_lib.learned.demos import demo_transitions
from lfdc.skills_lib.learned.env import CONTROL_DT_S
from lfdc.skills_lib.learned.observation import observation_size
from lfdc.skills_lib.learned.spec import contact_spec
from lfdc.skills_lib.manifest import SkillManifest
from lfdc.skills_lib.store import SkillStore, registry_with_store
from tests.skills_lib.test_store import assemble, transport_manifest


def transport_skill(robots: int) -> SkillManifest:
    """A stored transport skill's manifest, as lfdc learn writes it, for ``robots`` robots."""
    manifest = transport_manifest()
    signature = manifest.signature.model_copy(
        update={"robots_min": robots, "robots_max": robots, "entity_kinds": ["object", "zone"]}
    )
    return manifest.model_copy(update={"signature": signature})


def test_each_sorting_push_refers_to_the_stored_transport_skill_that_fits(
    demo_video: Callable[..., Path], tmp_path: Path
) -> None:
    video = demo_video("colour_sorting", 2)
    one = SkillStore(tmp_path / "one_robot", shipped=False)
    one.add(assemble(tmp_path / "a"), transport_skill(1))
    one.add(assemble(tmp_path / "b", 1), transport_skill(1))  # transport@2, the newest
    registry = registry_with_store(one)
    result = compile_video(video, registry=registry)
    task = result.task
    assert task.family == "colour_sorting"
    pushes = [s for s in task.segments if s.label == "transport"]
    assert len({s.goal.object for s in pushes}) == 4  # type: ignore[union-attr]
    assert {s.goal.type for s in pushes} == {"zone_by_attribute"}
    assert {s.skill for s in pushes} == {"transport@2"}
    assert task.learn == []
    assert check_task(task, registry) == []
    # One turn per object (approach, contact, push, detach, retreat) by one role; the waiting
    # robot's drifts between objects are no segments, and a turn waits for the other role's
    # turn that ended before it in the demo.
    assert len(pushes) == 4
    role_of = {s.id: s.roles[0] for s in task.segments}
    for push in pushes:
        cycle = [
            s for s in task.segments
            if getattr(s.goal, "object", getattr(s.goal, "reference", None)) == push.goal.object  # type: ignore[union-attr]
        ]  # fmt: skip
        labels = [s.label for s in cycle]
        assert {"approach", "move_to_contact", "transport"} <= set(labels)
        assert len(labels) == len(set(labels))  # one of each: detach, retreat if it came to that
        assert {role_of[s.id] for s in cycle} == {role_of[push.id]}
    turns = [e for e in task.edges if role_of[e.source] != role_of[e.target]]
    assert turns and all(role_of[e.target] != role_of[e.source] for e in turns)
    graph = order_graph(task)
    by_demo = sorted(pushes, key=lambda s: s.provenance.frames[0])  # type: ignore[union-attr]
    for before, after in itertools.pairwise(by_demo):  # the demo's turns, in its order
        assert nx.has_path(graph, before.id, after.id), (before.id, after.id)

    # A stored transport for two robots does not push what one robot pushed alone: the
    # sorting task then lists a new version to learn instead of misusing it.
    two = SkillStore(tmp_path / "two_robots", shipped=False)
    two.add(assemble(tmp_path / "c"), transport_skill(2))
    settings = CompileSettings(robot_size_m=default_profile().robots.body_size_m)
    again = compile_tracks(
        result.tracks, video=video, settings=settings, registry=registry_with_store(two)
    ).task
    pushes = [s for s in again.segments if s.label == "transport"]
    assert {s.skill for s in pushes} == {"transport@2"}
    assert [(e.skill, sorted(e.segments)) for e in again.learn] == [
        ("transport@2", sorted(s.id for s in pushes))
    ]
    # What lfdc learn makes of it: a one-robot push on colour-sorting scenes, learned from
    # every push of the demo (each robot's own, into the zone of the object's colour).
    spec = contact_spec(again, again.learn[0])
    assert (spec.robots, spec.family, spec.mode) == (1, "colour_sorting", "transport")
    demo = demo_transitions(
        video, spec, reward="ik", prior=True, residual_scale=0.2, action_repeat=1
    )
    assert demo.observations.shape[1] == observation_size(1)
    assert np.isfinite(demo.observations).all() and np.isfinite(demo.actions).all()
    frame = {k.id: k.frame for k in again.keypoints}
    step = round(result.tracks.fps * CONTROL_DT_S)
    assert len(demo) == sum(  # every push of the demo, sampled at the env's control period
        len(range(frame[s.start], frame[s.end] - step + 1, step)) for s in pushes
    )
    assert demo.dones.sum() >= 1  # a push that ended within 5 cm of its zone's centre
