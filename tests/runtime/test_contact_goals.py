"""Contact tasks' goals in the executor: pushers reach their contact points with the PD
skills, object goals are fixed when their segment starts, sorting picks the zone by colour,
and an object already in its zone is left alone."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.taskfile import load_task
from lfdc.runtime.binding import bind
from lfdc.runtime.contact_goals import PRECONTACT_PITCH_M, ObjectPoseResolver, spread
from lfdc.runtime.executor import Executor
from lfdc.runtime.goals import WorldView
from lfdc.runtime.resolvers import make_resolver
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import Scene
from lfdc.sim.world import World
from lfdc.skills_lib.base import Skill
from lfdc.skills_lib.registry import SkillSpec, default_registry

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _contact_only(name: str) -> TaskGraph:
    """The example's approach and move-to-contact segments alone (no learned skill)."""
    task = load_task(EXAMPLES / f"{name}.yaml").task
    keep = {"s_approach", "s_contact"}
    return task.model_copy(
        update={
            "segments": [s for s in task.segments if s.id in keep],
            "edges": [e for e in task.edges if e.source in keep and e.target in keep],
            "learn": [],
        }
    )


def _view(scene: Scene, world: World) -> WorldView:
    poses = world.object_poses()
    return WorldView(
        world.time_s,
        {r: p for r, p in zip(world.robot_ids, world.robot_poses(), strict=True)},
        poses,
        {o.id: o for o in scene.objects},
        (scene.table.width_m, scene.table.height_m),
        zone_centres={z.id: np.array([z.x, z.y]) for z in scene.zones},
        zone_colours={z.id: z.colour for z in scene.zones},
    )


@pytest.mark.parametrize(
    ("family", "seed"),
    [("object_transport", 108), ("object_transport", 116), ("object_rotate", 101)],
)
def test_pushers_reach_their_contacts_with_the_pd_skills(family: str, seed: int) -> None:
    world = World(generate_scene(family, seed))
    result = Executor(_contact_only(family), world).run(raise_on_failure=False)
    assert result.success, result.reason
    box = world.object_poses()["box"]
    gaps = [float(np.linalg.norm(p[:2] - box[:2])) for p in world.robot_poses()]
    assert max(gaps) < 0.09  # both robots against the 8-10 cm box


def test_precontact_points_leave_room_to_turn() -> None:
    points = spread(np.array([[0.10, 0.20], [0.10, 0.246]]))
    assert float(np.linalg.norm(points[1] - points[0])) == pytest.approx(PRECONTACT_PITCH_M)
    assert np.allclose(points.mean(axis=0), [0.10, 0.223])


def test_a_turn_is_measured_from_the_pose_at_the_segment_start_across_retries() -> None:
    task = load_task(EXAMPLES / "object_rotate.yaml").task
    scene = generate_scene("object_rotate", 5)
    world = World(scene)
    binding = bind(task, scene)
    seg = next(s for s in task.segments if s.id == "s_rotate")
    memory: dict = {}
    first = make_resolver(seg, [0, 1], binding, memory)
    target = first.resolve(_view(scene, world))[0]
    start_theta = float(world.object_poses()["box"][2])
    goal_theta = target.params["object_goal_theta"]
    assert math.isclose(
        abs(math.remainder(goal_theta - start_theta, 2 * math.pi)), 3.14159, abs_tol=1e-6
    )
    world.step(30)  # a retry later, from wherever the box is: the same goal
    retry = make_resolver(seg, [0, 1], binding, memory)
    assert isinstance(retry, ObjectPoseResolver)
    assert retry.resolve(_view(scene, world))[0].params["object_goal_theta"] == goal_theta
    assert not retry.holds(_view(scene, world))


def test_sorting_pushes_each_object_to_the_zone_of_its_colour() -> None:
    task = load_task(EXAMPLES / "colour_sorting.yaml").task
    scene = generate_scene("colour_sorting", 3)
    binding = bind(task, scene)
    view = _view(scene, World(scene))
    for k in range(1, 5):
        seg = next(s for s in task.segments if s.id == f"s_transport_{k}")
        target = make_resolver(seg, [0, 1], binding).resolve(view)[0]
        colour = next(o.colour for o in scene.objects if o.id == target.object_id)
        zone = next(z for z in scene.zones if z.colour == colour)
        assert np.allclose(target.params["object_goal_xy"], [zone.x, zone.y])


class NeverRun(Skill):
    """Stands for the transport skill where none may run: making it is an error."""

    skill_id = "transport"

    def setup(self, **resources: object) -> None:
        raise AssertionError("the transport skill was made for an object already in place")

    def initialise(self, robots, targets) -> None:  # type: ignore[no-untyped-def]
        raise AssertionError("unreachable")

    def update(self, observation):  # type: ignore[no-untyped-def]
        raise AssertionError("unreachable")


def test_an_object_already_in_its_zone_is_left_alone() -> None:
    task = load_task(EXAMPLES / "colour_sorting.yaml").task
    scene = generate_scene("colour_sorting", 3)
    binding = bind(task, scene)
    item = binding.objects["item_1"]
    obj = next(o for o in scene.objects if o.id == item)
    zone = next(z for z in scene.zones if z.colour == obj.colour)
    moved = [
        o.model_copy(update={"x": zone.x, "y": zone.y}) if o.id == item else o
        for o in scene.objects
    ]
    scene = scene.model_copy(update={"objects": moved})
    # Only item_1's cycle, which must be skipped whole: nothing is learned or driven.
    segs = [s for s in task.segments if s.id.endswith("_1")]
    ids = {s.id for s in segs}
    task = task.model_copy(
        update={
            "segments": segs,
            "edges": [e for e in task.edges if e.source in ids and e.target in ids],
            "learn": [],
        }
    )
    registry = default_registry()
    registry.register(
        SkillSpec(
            "transport", 1, "learned", f"{__name__}:NeverRun", frozenset({"zone_by_attribute"})
        )
    )
    result = Executor(task, World(scene), binding=bind(task, scene), registry=registry).run(
        raise_on_failure=False
    )
    assert result.success, result.reason
    assert all(s.state == "done" and s.reason.startswith("left alone") for s in result.segments)
    assert result.time_s < 1.0
