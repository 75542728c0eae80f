"""The naive-SAC baseline: its env, its rewards, and a tiny real SB3 run end to end."""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from lfdc.errors import LfdcError
from lfdc.runtime.baseline.env import (
    CONTROL_DT_S,
    LINE_SPACING_M,
    RING_RADIUS_M,
    TRAIN_SEED_BASE,
    BehaviourEnv,
    ScaledObservation,
    episode_seconds,
)
from lfdc.runtime.baseline.rewards import RewardWeights, assign_slots, line_reward, ring_reward
from lfdc.sim.generate import generate_scene
from lfdc.sim.success import path_slots

# One xdist worker runs this module: its module fixtures (tiny trained models) are built once.
pytestmark = pytest.mark.xdist_group("test_baseline")

CASES = [("intruder_attack", 3), ("intruder_attack", 5), ("leader_follower", 4)]


@pytest.mark.parametrize(("family", "robots"), CASES, ids=[f"{f}-{n}" for f, n in CASES])
def test_env_passes_gymnasium_checker(family: str, robots: int) -> None:
    from stable_baselines3.common.env_checker import check_env

    env = BehaviourEnv(family, robots)
    check_env(env, warn=True)
    check_env(ScaledObservation(BehaviourEnv(family, robots)), warn=True)  # what SAC sees
    obs, info = env.reset(seed=3)
    assert obs.shape == (6 * robots + 8,)
    assert info["scene_seed"] >= TRAIN_SEED_BASE
    assert env.action_space.shape == (2 * robots,)


def test_episode_matches_the_runtime_trial_and_ends_judged() -> None:
    env = BehaviourEnv("leader_follower", 3)
    env.reset(options={"scene_seed": 5})
    assert env.scene is not None
    assert env.max_steps == round(episode_seconds(env.scene) / CONTROL_DT_S)
    truncated, steps, info = False, 0, {}
    while not truncated:
        _, reward, terminated, truncated, info = env.step(np.zeros(6, dtype=np.float32))
        assert not terminated and math.isfinite(reward)
        steps += 1
    assert steps == env.max_steps
    assert info["is_success"] is False  # robots that never move do not form a line
    assert env.rollout().robot_poses.shape == (steps + 1, 3, 3)
    intruder = BehaviourEnv("intruder_attack", 3)
    intruder.reset(options={"scene_seed": 5})
    assert intruder.max_steps == 300  # the ring segment's 30 s


def test_same_scene_seed_same_episode() -> None:
    a, b = BehaviourEnv("intruder_attack", 3), BehaviourEnv("intruder_attack", 3)
    oa, _ = a.reset(options={"scene_seed": 11})
    ob, _ = b.reset(options={"scene_seed": 11})
    np.testing.assert_array_equal(oa, ob)
    action = np.full(6, 0.5, dtype=np.float32)
    for _ in range(20):
        oa, ra, *_ = a.step(action)
        ob, rb, *_ = b.step(action)
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb


def test_intruder_hidden_until_it_appears() -> None:
    env = BehaviourEnv("intruder_attack", 3)
    obs, _ = env.reset(options={"scene_seed": 2})
    assert obs[-1] == 0.0  # the visibility flag
    _, reward, *_ = env.step(np.zeros(6, dtype=np.float32))
    assert reward == 0.0
    for _ in range(25):  # the intruder appears within 2 s
        obs, *_ = env.step(np.zeros(6, dtype=np.float32))
    assert obs[-1] == 1.0


def test_observation_gives_the_target_in_each_robot_frame() -> None:
    env = BehaviourEnv("leader_follower", 3)  # the leader is on the table from the start
    obs, _ = env.reset(options={"scene_seed": 1})
    assert env.world is not None
    poses = env.world.robot_poses()
    leader = env.world.object_poses()["leader"]
    per_robot = obs[:18].reshape(3, 6)
    d = leader[:2] - poses[:, :2]
    np.testing.assert_allclose(np.hypot(per_robot[:, 0], per_robot[:, 1]), np.hypot(*d.T), 1e-5)
    bearing = np.arctan2(per_robot[:, 1], per_robot[:, 0]) + poses[:, 2]
    np.testing.assert_allclose(np.cos(bearing), d[:, 0] / np.hypot(*d.T), atol=1e-5)
    np.testing.assert_allclose(obs[18:20], leader[:2], atol=1e-6)


def test_ring_reward_is_highest_at_the_goal_formation() -> None:
    target = np.array([0.4, 0.3])
    ang = np.array([0.0, 2.1, 4.2])
    on_ring = target + RING_RADIUS_M * np.column_stack([np.cos(ang), np.sin(ang)])
    near = target + 0.2 * np.column_stack([np.cos(ang), np.sin(ang)])
    far = on_ring + np.array([0.25, 0.1])
    r_goal, r_near, r_far = (ring_reward(p, target, RING_RADIUS_M) for p in (on_ring, near, far))
    assert r_goal.all_within and not r_near.all_within
    assert r_goal.reward > r_near.reward > r_far.reward
    touching = ring_reward(on_ring, target, RING_RADIUS_M, contact_fraction=1.0)
    assert touching.reward < r_goal.reward
    # The paper's proximity reward cannot tell an even ring from a bunched one; the
    # optional gap term can.
    bunched = target + RING_RADIUS_M * np.column_stack([np.cos(ang / 7), np.sin(ang / 7)])
    assert ring_reward(bunched, target, RING_RADIUS_M).reward == pytest.approx(r_goal.reward)
    gap = RewardWeights(gap=1.0)
    even, uneven = (ring_reward(p, target, RING_RADIUS_M, weights=gap) for p in (on_ring, bunched))
    assert even.reward > uneven.reward


def test_line_reward_is_highest_on_the_slots() -> None:
    leader_path = np.array([[0.2, 0.3], [0.3, 0.3], [0.4, 0.3]])
    leader = np.array([0.45, 0.3, 0.0])
    slots = path_slots(leader_path, leader, 3, LINE_SPACING_M)
    np.testing.assert_allclose(slots[:, 0], [0.37, 0.29, 0.21], atol=1e-9)
    shuffled = slots[[2, 0, 1]]
    assert list(assign_slots(shuffled, slots)) == [2, 0, 1]
    r_goal = line_reward(shuffled, slots)  # the order of the robots does not matter
    r_off = line_reward(slots + np.array([0.0, 0.1]), slots)
    assert r_goal.all_within and r_goal.mean_error_m == pytest.approx(0.0)
    assert r_goal.reward > r_off.reward


def test_rejects_contact_tasks_and_bad_robot_counts() -> None:
    with pytest.raises(LfdcError, match="did you mean 'intruder_attack'"):
        BehaviourEnv("intruder_atack", 3)
    with pytest.raises(LfdcError, match="transport's and rotate's: lfdc learn --reward naive"):
        BehaviourEnv("object_transport", 2)
    with pytest.raises(LfdcError, match="its baseline env is SortingEnv"):
        BehaviourEnv("colour_sorting", 2)
    with pytest.raises(LfdcError, match=r"2\.\.10 robots"):
        BehaviourEnv("leader_follower", 1)


def test_episode_seconds_follow_the_leader_path() -> None:
    scene = generate_scene("leader_follower", 0, 3)
    leader = next(o for o in scene.objects if o.kind == "leader")
    assert leader.path is not None
    assert episode_seconds(scene) > leader.path.start_s + 5.0


# --- a tiny real SAC run -----------------------------------------------------------------


@pytest.fixture(scope="module")
def tiny_models(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, object]:
    from lfdc.runtime.baseline.train import TrainConfig, train_baseline

    root = tmp_path_factory.mktemp("baseline")
    config = TrainConfig("intruder_attack", 3, steps=300, seed=7, learning_starts=100)
    a, b = root / "a.zip", root / "b.zip"
    manifest = train_baseline(config, a)
    train_baseline(config, b)
    return a, b, manifest


def test_tiny_sac_trains_saves_loads_and_evaluates(tiny_models: tuple[Path, Path, object]) -> None:
    from lfdc.runtime.baseline.train import evaluate_baseline, read_manifest

    path, _, manifest = tiny_models
    saved = read_manifest(path)
    assert saved == manifest
    assert saved.env_steps == 300 and saved.train_wall_s > 0
    assert saved.config.net_arch == (64, 64) and saved.config.train_freq >= 4
    report = evaluate_baseline(path, trials=2, seed=0)
    assert [t.scene_seed for t in report.trials] == [0, 1]
    assert 0.0 <= report.success_rate <= 1.0
    for t in report.trials:
        assert t.outcome in ("success", "failure") and t.reason
        assert "max_radius_error_m" in t.metrics and "episode_return" in t.metrics
    doc = report.to_json()
    assert doc["model"]["budget"]["env_steps"] == 300
    json.dumps(doc)


def test_same_seed_same_model_and_result(tiny_models: tuple[Path, Path, object]) -> None:
    from lfdc.runtime.baseline.train import evaluate_baseline, read_manifest

    a, b, _ = tiny_models
    assert read_manifest(a).policy_sha256 == read_manifest(b).policy_sha256
    ra, rb = (evaluate_baseline(p, trials=1, seed=3) for p in (a, b))
    assert ra.trials[0].metrics == rb.trials[0].metrics


def test_eval_refuses_training_scenes_and_foreign_files(
    tiny_models: tuple[Path, Path, object], tmp_path: Path
) -> None:
    from lfdc.runtime.baseline.train import MANIFEST_NAME, evaluate_baseline, read_manifest

    path = tiny_models[0]
    with pytest.raises(LfdcError, match="overlap the training scenes"):
        evaluate_baseline(path, trials=2, seed=TRAIN_SEED_BASE)
    plain = tmp_path / "plain.zip"
    with zipfile.ZipFile(plain, "w") as z:
        z.writestr("data", "{}")
    with pytest.raises(LfdcError, match=MANIFEST_NAME):
        read_manifest(plain)
    tampered = tmp_path / "tampered.zip"
    with zipfile.ZipFile(path) as src, zipfile.ZipFile(tampered, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            dst.writestr(name, data + b"x" if name == "policy.pth" else data)
    with pytest.raises(LfdcError, match="hash"):
        read_manifest(tampered)


def test_cli_eval_writes_json(tiny_models: tuple[Path, Path, object], tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lfdc.cli import app

    runner = CliRunner()
    out = tmp_path / "eval.json"
    args = ["baseline", "eval", str(tiny_models[0]), "--trials", "1", "--seed", "4"]
    result = runner.invoke(app, [*args, "--json", str(out)])
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["n_trials"] == 1 and doc["method"] == "naive_sac"
    bad = runner.invoke(
        app, ["baseline", "train", "object_rotate", "-o", str(tmp_path / "m.zip"), "--steps", "9"]
    )
    assert isinstance(bad.exception, LfdcError)  # lfdc.cli.main prints it and exits 1
    assert "lfdc learn --reward naive" in str(bad.exception)
