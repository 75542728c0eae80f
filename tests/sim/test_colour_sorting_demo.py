"""The colour-sorting demonstrator: turns, a partner that keeps out of the way, re-pushes."""

from __future__ import annotations

import numpy as np
import pytest

from lfdc.sim.demonstrators.base import CONTROL_EVERY
from lfdc.sim.demonstrators.record import run_demo
from lfdc.sim.families.colour_sorting import ColourSorting
from lfdc.sim.generate import generate_scene
from lfdc.sim.world import World


# 62000: the waiting robot stood where the pusher had to turn; 62020: the pusher drove its
# waiting partner into the wall; 62028: a robot on its way brushed a sorted object out.
@pytest.mark.parametrize("seed", [62000, 62020, 62028])
def test_seeds_where_the_robots_got_in_each_others_way_are_sorted(seed: int) -> None:
    run = run_demo(generate_scene("colour_sorting", seed), seed)
    assert run.success, f"seed {seed} failed after {run.world.time_s:.1f} s"


def test_an_object_out_of_its_zone_after_the_last_turn_gets_another_turn() -> None:
    scene = generate_scene("colour_sorting", 5)
    world = World(scene)
    demo = ColourSorting(scene, world, np.random.default_rng([5, 101]))
    first = list(demo.order)
    demo.turn = len(first)  # as if every turn were taken and every object then knocked out
    step = 0
    while True:
        if step % CONTROL_EVERY == 0:
            world.set_wheel_speeds(demo.control())
            if demo.over():
                break
        world.step()
        step += 1
    assert demo.success(), f"not sorted after {world.time_s:.1f} s"
    assert sorted(demo.order[len(first) :]) == sorted(first)  # each object a second turn


def test_an_object_already_in_its_zone_is_left_alone() -> None:
    scene = generate_scene("colour_sorting", 5)
    obj = scene.objects[0]
    zone = next(z for z in scene.zones if z.colour == obj.colour)
    moved = obj.model_copy(update={"x": zone.x, "y": zone.y})
    scene = scene.model_copy(update={"objects": [moved, *scene.objects[1:]]})
    run = run_demo(scene, 5)
    assert run.success
    path = np.array(run.recorder.object_rows)[:, 0, :2]
    assert float(np.max(np.hypot(*(path - path[0]).T))) < 0.002
    pushed = {s.target for s in run.recorder.skills if s.skill == "transport"}
    assert obj.id not in pushed and len(pushed) == 3
