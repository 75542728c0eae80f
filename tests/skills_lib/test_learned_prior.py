"""The PD pushing prior alone, on the scenes whose failures shaped it (found on dev seeds).

Rotate: the contact planner may put the couple on either pair of faces; the prior works in
the quarter-turned frame the robots are on (it turned the box the wrong way before).
Transport: two pushers that close in on each other aim apart (they pressed their corners
together and the episode ended as a collision before).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.observation import ContactGoal
from lfdc.skills_lib.learned.prior import PushPrior
from lfdc.skills_lib.learned.spec import contact_spec, learn_entries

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
