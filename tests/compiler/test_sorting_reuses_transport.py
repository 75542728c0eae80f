"""Compiling a colour-sorting demo: each object's push is the transport pattern, and the task
refers to a stored transport skill that pushes as the demo did, so nothing is left to learn."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from lfdc.compiler.compile import compile_tracks, compile_video
from lfdc.compiler.vision.profile import default_profile
from lfdc.dsl.checks import check_task
from lfdc.dsl.header import CompileSettings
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
