"""Colour sorting end to end: a compiled sorting demo run by the executor with a stored
one-robot transport skill, the two robots taking turns as the demo's robots did."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

import pytest

from lfdc.compiler.compile import compile_video
from lfdc.errors import LfdcError
from lfdc.runtime.trial import run_trial
from lfdc.sim.generate import generate_scene
from lfdc.skills_lib.learned.learn import train
from lfdc.skills_lib.learned.learn_task import learn_task
from lfdc.skills_lib.learned.skill_folder import store_skill
from lfdc.skills_lib.learned.spec import contact_spec
from lfdc.skills_lib.store import SkillStore, registry_with_store
from tests.runtime.test_learned_transport import UNTRAINED


@pytest.fixture(scope="module")
def sorting(
    demo_video: Callable[..., Path], tmp_path_factory: pytest.TempPathFactory
) -> tuple[object, SkillStore, Path]:
    """The compiled task, a store with its one-robot transport (untrained residual) and the
    task file."""
    root = tmp_path_factory.mktemp("sorting_skills")
    result = compile_video(demo_video("colour_sorting", 2))
    task = result.task
    task_file = result.save(root / "colour_sorting.yaml")
    assert [e.skill for e in task.learn] == ["transport@1"]
    spec = contact_spec(task, task.learn[0])
    assert (spec.robots, spec.family) == (1, "colour_sorting")
    store = SkillStore(root, shipped=False)
    store_skill(train(spec, replace(UNTRAINED), root / ".runs"), store, "transport", 1)
    return task, store, task_file


@pytest.mark.parametrize(("seed", "sensing"), [(310004, "state"), (320001, "camera")])
def test_two_robots_sort_four_objects_in_turns_with_the_stored_skill(
    sorting: tuple[object, SkillStore, Path], seed: int, sensing: str
) -> None:
    task, store, _ = sorting
    result = run_trial(
        task,  # type: ignore[arg-type]
        generate_scene("colour_sorting", seed),
        registry=registry_with_store(store),
        sensing=sensing,  # type: ignore[arg-type]
    )
    assert result.outcome == "success", result.reason
    pushes = [s for s in result.segments if s["id"].startswith("s_transport")]
    assert len(pushes) == 4
    assert all(s["state"] == "done" for s in pushes)  # pushed, or left alone if in place


def test_learning_a_sorting_push_with_the_goal_classifier_says_to_use_the_ik_reward(
    sorting: tuple[object, SkillStore, Path], tmp_path: Path
) -> None:
    _, _, task_file = sorting
    store = SkillStore(tmp_path / "store", shipped=False)
    with pytest.raises(LfdcError, match=r"zone_by_attribute goal: learn it with --reward ik"):
        learn_task(task_file, tmp_path / "no_demos", store, reward="full")
