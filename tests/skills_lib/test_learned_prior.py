"""The PD pushing prior alone, on the scenes whose failures shaped it (found on dev seeds).

Rotate: the contact planner may put the couple on either pair of faces; the prior works in
the quarter-turned frame the robots are on (it turned the box the wrong way before).
Transport: two pushers that close in on each other aim apart (they pressed their corners
together and the episode ended as a collision before). One pusher alone (colour sorting's
small objects) steers the object it touches and goes round it when it slipped off.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.skills_lib.learned.config import LearnConfig
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.episode import contact_start
from lfdc.skills_lib.learned.observation import ContactGoal
from lfdc.skills_lib.learned.prior import PushPrior
from lfdc.skills_lib.learned.spec import ContactSpec, contact_spec, learn_entries

EXAMPLES = {"transport": "examples/object_transport.yaml", "rotate": "examples/object_rotate.yaml"}


def prior_episode(mode: str, scene_seed: int) -> dict:
    task = load_task(EXAMPLES[mode]).task
    env = ContactEnv(contact_spec(task, learn_entries(task)[0]), prior=True)
    env.reset(options={"scene_seed": scene_seed})
    info: dict = {}
    done = False
    while not done:
        _, _, term, trunc, info = env.step(np.zeros(4, dtype=np.float32))
        done = term or trunc
    return info


@pytest.mark.parametrize("scene_seed", [600020, 600022])
def test_the_rotate_prior_turns_a_box_held_on_its_other_pair_of_faces(scene_seed: int) -> None:
    info = prior_episode("rotate", scene_seed)
    assert info["is_success"], info["verdict"]


@pytest.mark.parametrize("scene_seed", [600000, 600009])
def test_the_transport_prior_keeps_its_pushers_apart(scene_seed: int) -> None:
    info = prior_episode("transport", scene_seed)
    assert info.get("end") != "the robots collided"
    assert info["is_success"], info["verdict"]


def test_the_rotate_prior_is_the_same_every_quarter_turn_of_the_box() -> None:
    goal = ContactGoal((0.4, 0.3), math.pi, 0.09, (0.8, 0.6))
    prior = PushPrior(goal)
    robots = np.array([[0.44, 0.23, math.pi / 2], [0.36, 0.37, -math.pi / 2]])
    box = np.array([0.4, 0.3, 0.0])
    # The same box a quarter turn on, and the goal with it: the same wheel commands.
    turned = PushPrior(ContactGoal((0.4, 0.3), 1.5 * math.pi, 0.09, (0.8, 0.6)))
    np.testing.assert_allclose(
        prior.wheels(robots, box),
        turned.wheels(robots, box + np.array([0.0, 0.0, math.pi / 2])),
        atol=1e-9,
    )


def sorting_spec() -> ContactSpec:
    """The one-robot push of a compiled colour-sorting task (as contact_spec reads it)."""
    return ContactSpec(
        skill="transport@1", segment_id="s_transport_item_1_pusher_a", mode="transport",
        robots=1, position_tolerance_m=0.05, rotation_tolerance_rad=math.radians(2.0),
        rotation_rad=0.0, episode_s=25.0, w1_classifier=1.0, w2_keypoint=0.1, w3_failure=1.0,
        family="colour_sorting",
    )  # fmt: skip


def test_a_sorting_episode_pushes_one_drawn_object_into_the_zone_of_its_colour() -> None:
    start = contact_start(
        "transport", 700003, np.random.default_rng(700003), robots=1, family="colour_sorting"
    )
    again = contact_start(
        "transport", 700003, np.random.default_rng(700003), robots=1, family="colour_sorting"
    )
    scene = start.scene
    assert len(scene.robots) == 1 and len(scene.objects) == 4  # the others stay in the way
    assert again.object_id == start.object_id and again.scene == scene  # drawn from the seed
    obj = next(o for o in scene.objects if o.id == start.object_id)
    zone = next(z for z in scene.zones if z.colour == obj.colour)
    assert start.goal.goal_xy == (zone.x, zone.y)
    assert start.goal.object_shape == obj.shape
    robot = scene.robots[0]
    assert math.hypot(robot.x - obj.x, robot.y - obj.y) < obj.size_m / 2 + 0.035  # at contact


def test_one_pusher_alone_sorts_objects_of_either_shape() -> None:
    # The single-pusher prior steers what it touches and goes round what it slipped off;
    # before it pushed straight on and missed the zone on most scenes (5 of 40).
    env = ContactEnv(sorting_spec(), prior=True)
    shapes = set()
    for seed in range(700000, 700010):
        env.reset(options={"scene_seed": seed})
        shapes.add(env.episode_start.goal.object_shape)
        info: dict = {}
        done = False
        while not done:
            _, _, term, trunc, info = env.step(np.zeros(2, dtype=np.float32))
            done = term or trunc
        assert info["is_success"], (seed, info["verdict"])
    assert shapes == {"box", "cylinder"}


def test_a_one_robot_and_a_two_robot_transport_never_share_a_run() -> None:
    # Learned into one store under one name, they resumed each other's checkpoints (SB3:
    # "observation spaces do not match") before the spec entered the run's key.
    task = load_task(EXAMPLES["transport"]).task
    two = contact_spec(task, learn_entries(task)[0])
    one = sorting_spec()
    config = LearnConfig()
    assert config.run_key(one.to_json()) != config.run_key(two.to_json())
    renamed = replace(two, skill="transport@7")  # the name alone does not make a new run
    assert config.run_key(renamed.to_json()) == config.run_key(two.to_json())
