"""The stored learned skill: written with hashes, refused when damaged, run through the
skill lifecycle in the simulator, and ``lfdc learn``'s user errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.errors import LfdcError
from lfdc.sim.families import FAMILIES
from lfdc.sim.success import Rollout
from lfdc.sim.world import World
from lfdc.skills_lib.base import Observation, SkillTarget, Status
from lfdc.skills_lib.learned.config import LearnConfig
from lfdc.skills_lib.learned.episode import contact_start
from lfdc.skills_lib.learned.learn import train
from lfdc.skills_lib.learned.skill import LearnedSkill
from lfdc.skills_lib.learned.skill_folder import POLICY_FILE, store_skill
from lfdc.skills_lib.learned.spec import contact_spec, learn_entries
from lfdc.skills_lib.manifest import MANIFEST_FILE
from lfdc.skills_lib.store import SkillStore, registry_with_store

# No gradient step happens before learning_starts: the stored policy is SAC's initial one,
# whose residual starts near zero, so the skill should push like the prior does.
UNTRAINED = LearnConfig(
    reward="ik", vec="dummy", n_envs=1, learning_starts=10_000, max_steps=50, eval_scenes=1,
    checkpoint_every_s=3600.0, select_scenes=0,
)  # fmt: skip


@pytest.fixture(scope="module")
def stored(tmp_path_factory: pytest.TempPathFactory) -> Path:
    root = tmp_path_factory.mktemp("skills")
    task = load_task("examples/object_transport.yaml").task
    spec = contact_spec(task, learn_entries(task)[0])
    result = train(spec, replace(UNTRAINED, budget_s=600.0), root / ".runs" / "t")
    return store_skill(result, SkillStore(root, shipped=False), "transport", 1).path


def test_a_stored_skill_lists_every_file_with_its_sha256(stored: Path) -> None:
    manifest = json.loads((stored / MANIFEST_FILE).read_text())
    assert stored.name == "transport@1"
    assert manifest["kind"] == "learned" and manifest["signature"]["robots_min"] == 2
    assert set(manifest["files"]) >= {POLICY_FILE, "curve.csv"}
    assert "lfdc" in manifest["library_versions"] and "prior_alone_eval" in manifest["metrics"]
    assert SkillStore(stored.parent, shipped=False).get("transport").ref == "transport@1"


def test_storing_again_takes_the_next_version(stored: Path, tmp_path: Path) -> None:
    root = tmp_path / "skills"
    shutil.copytree(stored, root / "transport@1")
    task = load_task("examples/object_transport.yaml").task
    spec = contact_spec(task, learn_entries(task)[0])
    result = train(spec, replace(UNTRAINED, budget_s=600.0), tmp_path / "run")
    assert store_skill(result, SkillStore(root, shipped=False), "transport", 1).ref == "transport@2"


@pytest.mark.parametrize("damage", ["truncate", "edit"])
def test_a_damaged_policy_file_is_refused_naming_it(
    stored: Path, tmp_path: Path, damage: str
) -> None:
    folder = tmp_path / stored.name
    shutil.copytree(stored, folder)
    policy = folder / POLICY_FILE
    data = bytearray(policy.read_bytes())
    if damage == "truncate":
        policy.write_bytes(data[:100])
    else:
        data[-10] ^= 0x01
        policy.write_bytes(bytes(data))
    with pytest.raises(LfdcError, match=rf"refused: .*/{POLICY_FILE}: sha256 differs"):
        LearnedSkill().setup(path=folder)


def test_an_unreadable_manifest_is_refused_naming_it(stored: Path, tmp_path: Path) -> None:
    folder = tmp_path / stored.name
    shutil.copytree(stored, folder)
    (folder / MANIFEST_FILE).write_text("{ not json")
    with pytest.raises(LfdcError, match=rf"{MANIFEST_FILE}: "):
        LearnedSkill().setup(path=folder)


def test_the_registry_makes_the_stored_skill_and_it_pushes_the_box_to_the_goal(
    stored: Path,
) -> None:
    registry = registry_with_store(SkillStore(stored.parent, shipped=False))
    skill = registry.make("transport@1")
    start = contact_start("transport", 500, np.random.default_rng(0))
    world = World(start.scene)
    ids = list(world.robot_ids)
    params = {
        "object_goal_xy": start.goal.goal_xy, "object_goal_theta": None,
        "position_tolerance_m": 0.05, "rotation_tolerance_rad": 0.035,
        "table_size": start.goal.table_size_m, "object_size_m": start.goal.object_size_m,
    }  # fmt: skip
    target = SkillTarget(np.array(start.goal.goal_xy), object_id=start.object_id, params=params)
    skill.initialise(ids, {r: target for r in ids})
    status, boxes = Status.RUNNING, []
    while status is Status.RUNNING and world.time_s < 30.0:
        obs = Observation(
            time_s=world.time_s,
            robot_poses=dict(zip(ids, world.robot_poses(), strict=True)),
            object_poses=world.object_poses(),
        )
        status, wheels = skill.update(obs)
        world.set_wheel_speeds(np.array([wheels[r] for r in ids]))
        world.step(3)  # a 20 Hz executor: the skill keeps its 10 Hz decisions itself
        boxes.append(world.object_poses()[start.object_id])
    assert status is Status.SUCCESS
    rollout = Rollout(
        0.05, tuple(ids), np.zeros((len(boxes), 2, 3)), ("box",), np.array(boxes)[:, None]
    )
    assert FAMILIES.get("object_transport").judge(rollout, goal_xy=start.goal.goal_xy).success


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--budget", "soon"], "--budget: cannot read 'soon'"),
        (["--reward", "fancy"], "--reward: unknown reward 'fancy'"),
        (["--skill", "rotate"], "--skill: task 'object_transport' does not learn 'rotate'"),
        (["--budget", "0m"], "--budget: cannot read '0m'"),
        # the goal classifier's demos: none readable (an empty file, random bytes)
        (["--reward", "full"], "0 of 2 demos show segment 's_transport' reaching its goal"),
    ],
)
def test_lfdc_learn_user_errors_are_one_line_and_exit_1(
    tmp_path: Path, args: list[str], message: str
) -> None:
    demos = tmp_path / "demos"
    demos.mkdir()
    (demos / "a.mp4").write_bytes(b"")
    (demos / "b.mp4").write_bytes(np.random.default_rng(0).bytes(5000))
    cmd = [
        "learn",
        "examples/object_transport.yaml",
        "--demos",
        str(demos),
        "--skills",
        str(tmp_path / "s"),
        *args,
    ]
    proc = subprocess.run([sys.executable, "-m", "lfdc", *cmd], capture_output=True, text=True)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]


def test_learning_a_task_stores_the_next_version_and_points_the_task_file_at_it(
    stored: Path, tmp_path: Path, demo_video
) -> None:
    from lfdc.sim.groundtruth import truth_path_for
    from lfdc.skills_lib.learned.learn_task import learn_task

    root = tmp_path / "skills"
    shutil.copytree(stored, root / "transport@1")  # transport@1 is taken
    demos = tmp_path / "demos"
    demos.mkdir()
    video = demo_video("object_transport", 700_000)  # shared with test_learned_learn.py
    for src in (video, truth_path_for(video)):
        shutil.copyfile(src, demos / src.name.replace(video.stem, "object_transport_700000"))
    task_file = tmp_path / "task.yaml"
    shutil.copyfile("examples/object_transport.yaml", task_file)
    tiny = {"vec": "dummy", "n_envs": 1, "max_steps": 120, "learning_starts": 60,
            "batch_size": 32, "eval_scenes": 1, "select_scenes": 0}  # fmt: skip
    records = learn_task(
        task_file, demos, SkillStore(root, shipped=False), reward="ik", overrides=tiny
    )
    assert [r.ref for r in records] == ["transport@2"]
    manifest = json.loads((root / "transport@2" / MANIFEST_FILE).read_text())
    assert manifest["demos"][0]["sha256"] and manifest["metrics"]["env_steps"] == 120
    text = task_file.read_text()
    assert "skill: transport@2" in text and "transport@1" not in text
    assert "# the new contact skill: push the box together into the zone" in text
    doc = load_task(task_file)
    assert doc.task.learn[0].skill == "transport@2"
