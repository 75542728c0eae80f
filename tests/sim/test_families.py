"""The task-family registry: each family one record; a new family is one record registered.

A toy family (an intruder guarded in the table's left half) is added the way a user would:
its own scene generator, the intruder demonstrator and ring check reused, one registration.
Its demo is recorded, compiled from pixels and its task evaluated on the toy's own scenes.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from lfdc.compiler.compile import compile_video
from lfdc.runtime.evaluate import evaluate
from lfdc.sim.demonstrators.record import record_demo
from lfdc.sim.families import FAMILIES, TaskFamily, intruder_attack
from lfdc.sim.families.registry import FamilyRegistry, SceneParts
from lfdc.sim.generate import generate_scene
from lfdc.sim.placement import COLOURS, Placer, robots_in
from lfdc.sim.scene import ObjectSpec


def guard_left(rng: np.random.Generator, placer: Placer, n: int, seed: int) -> SceneParts:
    """An intruder in the left half, appearing after a second; the robots on the right."""
    ix, iy = float(rng.uniform(0.22, 0.30)), float(rng.uniform(0.25, 0.35))
    placer.reserve(ix, iy, 0.16)
    intruder = ObjectSpec(
        id="intruder", kind="intruder", shape="cylinder", colour=str(rng.choice(COLOURS)),
        size_m=0.05, mass_kg=1.0, friction=1.0, x=round(ix, 4), y=round(iy, 4),
        appear_s=1.0,
    )  # fmt: skip
    return robots_in(placer, rng, n, (0.45, 0.75), (0.05, 0.55)), [intruder], []


TOY = TaskFamily(
    name="guard_left",
    seed_index=100,
    generate=guard_left,
    demonstrator=intruder_attack.IntruderAttack,
    check=intruder_attack.check,
    default_robots=3,
    check_params=intruder_attack.FAMILY.check_params,
    reference_kind="intruder",
    description="surround an intruder in the left half of the table",
)


@pytest.fixture
def toy() -> Iterator[TaskFamily]:
    FAMILIES.register(TOY)
    try:
        yield TOY
    finally:
        FAMILIES.unregister(TOY.name)


def test_the_paper_families_are_registered_once_each() -> None:
    names = FAMILIES.names()
    assert names == (
        "intruder_attack", "leader_follower", "object_transport", "object_rotate",
        "colour_sorting",
    )  # fmt: skip
    assert len({f.seed_index for f in FAMILIES}) == len(names)


def test_a_family_name_or_seed_index_is_never_taken_twice() -> None:
    registry = FamilyRegistry((TOY,))
    with pytest.raises(ValueError, match="already registered"):
        registry.register(TOY)
    with pytest.raises(ValueError, match="seed_index 100"):
        registry.register(TaskFamily(**{**TOY.__dict__, "name": "other"}))


def test_a_toy_family_records_compiles_and_evaluates(toy: TaskFamily, tmp_path: Path) -> None:
    scene = generate_scene(toy.name, 3)
    assert scene.task == toy.name and scene.objects[0].x < 0.31
    video = record_demo(toy.name, 1, None, tmp_path / "guard.mp4")
    compiled = compile_video(video).task
    assert compiled.family == "intruder_attack"  # what the compiler sees: a ring
    task = compiled.model_copy(update={"family": toy.name})  # the user names the family
    report = evaluate(task, trials=4, seed=10, workers=1)
    assert report.family == toy.name
    assert [t.scene_seed for t in report.trials] == [10, 11, 12, 13]
    assert all(t.robots == 3 for t in report.trials)
    assert report.success_rate >= 0.75, [t.reason for t in report.trials]
