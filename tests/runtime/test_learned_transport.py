"""Transport and rotate tasks run end to end through the executor with a small stored policy:
approach and move-to-contact (PD), the stored learned skill pushes the box into the zone or
turns it half round, detach and retreat (PD), and the family's check judges it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.trial import run_trial
from lfdc.sim.generate import generate_scene
from lfdc.skills_lib.learned.config import LearnConfig
from lfdc.skills_lib.learned.learn import train
from lfdc.skills_lib.learned.skill_folder import store_skill
from lfdc.skills_lib.learned.spec import contact_spec, learn_entries
from lfdc.skills_lib.store import SkillStore, registry_with_store

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
EXAMPLE = EXAMPLES / "object_transport.yaml"
# A policy stored before any gradient step: its residual is near zero, so it pushes as the
# pushing prior does; what is tested is the plumbing, store -> registry -> executor.
UNTRAINED = LearnConfig(
    reward="ik", vec="dummy", n_envs=1, learning_starts=10_000, max_steps=50, eval_scenes=1,
    checkpoint_every_s=3600.0, select_scenes=0, budget_s=600.0,
)  # fmt: skip


def _untrained_store(root: Path, example: Path, name: str) -> SkillStore:
    task = load_task(example).task
    result = train(contact_spec(task, learn_entries(task)[0]), replace(UNTRAINED), root / ".runs")
    skills = SkillStore(root, shipped=False)
    store_skill(result, skills, name, 1)
    return skills


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> SkillStore:
    return _untrained_store(tmp_path_factory.mktemp("skills"), EXAMPLE, "transport")


@pytest.mark.parametrize(("seed", "sensing"), [(3, "state"), (5, "state"), (6, "camera")])
def test_a_transport_task_runs_end_to_end_with_a_stored_skill(
    store: SkillStore, seed: int, sensing: str
) -> None:
    task = load_task(EXAMPLE).task
    registry = registry_with_store(store)
    result = run_trial(
        task, generate_scene("object_transport", seed), registry=registry, sensing=sensing
    )
    assert result.outcome == "success", result.reason
    states = {s["id"]: s["state"] for s in result.segments}
    assert [states[s] for s in ("s_approach", "s_contact", "s_transport", "s_detach")] == [
        "done"
    ] * 4
    assert states["s_retreat"] in ("done", "holding")  # it ends at the task's end keypoint


@pytest.fixture(scope="module")
def rotate_store(tmp_path_factory: pytest.TempPathFactory) -> SkillStore:
    root = tmp_path_factory.mktemp("rotate_skills")
    return _untrained_store(root, EXAMPLES / "object_rotate.yaml", "rotate")


# 900005 under the camera: the box's tracked heading a quarter turn from the approach's, so
# move-to-contact planned the other pair of faces and failed at once (before the fix).
@pytest.mark.parametrize(("seed", "sensing"), [(3, "state"), (4, "camera"), (900005, "camera")])
def test_a_rotate_task_ends_when_the_turned_box_stops(
    rotate_store: SkillStore, seed: int, sensing: str
) -> None:
    """The rotate segment ends at the box's stop_moving keypoint: a box turned in place has
    moved (it timed out at every trial while only its centre's motion counted)."""
    task = load_task(EXAMPLES / "object_rotate.yaml").task
    result = run_trial(
        task,
        generate_scene("object_rotate", seed),
        registry=registry_with_store(rotate_store),
        sensing=sensing,
    )
    assert result.outcome == "success", result.reason
    states = {s["id"]: s["state"] for s in result.segments}
    assert states["s_rotate"] == "done" and states["s_detach"] == "done"
