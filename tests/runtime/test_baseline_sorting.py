"""The naive-SAC baseline of colour sorting: its env, its reward, a tiny real SB3 run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdc.runtime.baseline.env import ScaledObservation
from lfdc.runtime.baseline.rewards import sorting_reward
from lfdc.runtime.baseline.sorting_env import EPISODE_S, SortingEnv
from lfdc.runtime.baseline.train import TrainConfig, evaluate_baseline, train_baseline
from lfdc.sim.families.colour_sorting import ColourSorting

SCENE = 7000  # an evaluation scene of the paper run's sorting row


def test_env_passes_the_gymnasium_checker() -> None:
    from stable_baselines3.common.env_checker import check_env

    check_env(SortingEnv(2), warn=True)
    check_env(ScaledObservation(SortingEnv(2)), warn=True)  # what SAC sees
    assert SortingEnv(3).observation_space.shape == (3 * 14 + 4 * 5,)


def test_the_demonstrators_pushes_sort_every_object_and_end_the_episode() -> None:
    # The family's own demonstrator, its wheel speeds given as the env's actions: the env
    # scales, steps and judges as the simulator and the family's check do.
    env = SortingEnv(2)
    env.reset(options={"scene_seed": SCENE})
    assert env.world is not None and env.scene is not None
    demo = ColourSorting(env.scene, env.world, np.random.default_rng(0))
    top = np.array([env.scene.robot_params(r).max_wheel_speed_mps for r in env.scene.robots])
    pushed = 0.0
    for _ in range(env.max_steps):
        _, reward, terminated, truncated, info = env.step(demo.control() / top[:, None])
        pushed += reward
        if terminated or truncated:
            break
    assert terminated and info["is_success"], info
    assert info["verdict"] == "all 4 objects in the zone of their colour"
    assert env.judge().success and env.world.time_s < EPISODE_S

    env.reset(options={"scene_seed": SCENE})
    standing, steps = 0.0, 0
    while True:  # the robots standing still: the episode runs out, judged a failure
        _, reward, terminated, truncated, info = env.step(np.zeros(4))
        standing, steps = standing + reward, steps + 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == env.max_steps == round(EPISODE_S * 10)
    assert not info["is_success"] and info["verdict"].startswith("not in their zones")
    assert pushed > standing / 2  # sorting in half the time pays far more than standing


def test_same_scene_seed_same_episode() -> None:
    a, b = SortingEnv(2), SortingEnv(2)
    oa, _ = a.reset(options={"scene_seed": SCENE})
    ob, _ = b.reset(options={"scene_seed": SCENE})
    rng = np.random.default_rng(1)
    for _ in range(50):
        act = rng.uniform(-1, 1, 4)
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
    assert np.array_equal(oa, ob) and ra == rb


def test_sorting_reward_pays_for_objects_in_zones_and_a_robot_near_one() -> None:
    zones = np.array([[0.2, 0.1], [0.6, 0.1]])
    robots = np.array([[0.4, 0.4]])
    far = sorting_reward(np.array([[0.3, 0.3], [0.5, 0.3]]), zones, robots, [False, False])
    one_in = sorting_reward(np.array([[0.2, 0.1], [0.5, 0.3]]), zones, robots, [True, False])
    both = sorting_reward(zones, zones, robots, [True, True])
    assert far.reward < one_in.reward < both.reward and both.all_within
    near = sorting_reward(
        np.array([[0.3, 0.3], [0.5, 0.3]]), zones, np.array([[0.31, 0.3]]), [False, False]
    )
    assert near.reward > far.reward  # the same objects, a robot at one of them
    assert both.mean_error_m == pytest.approx(0.0)


def test_tiny_sac_trains_saves_and_evaluates_on_the_rows_scenes(tmp_path: Path) -> None:
    config = TrainConfig("colour_sorting", 2, steps=300, learning_starts=100, seed=3)
    manifest = train_baseline(config, tmp_path / "sorting.zip")
    assert manifest.env_steps == 300 and manifest.observation_shape == (48,)
    report = evaluate_baseline(tmp_path / "sorting.zip", trials=2, seed=SCENE)
    assert [t.scene_seed for t in report.trials] == [SCENE, SCENE + 1]
    assert report.family == "colour_sorting" and report.successes == 0  # 300 steps: nothing
    assert all(t.reason.startswith("not in their zones") for t in report.trials)
    again = evaluate_baseline(tmp_path / "sorting.zip", trials=2, seed=SCENE)
    assert [t.metrics for t in again.trials] == [t.metrics for t in report.trials]
