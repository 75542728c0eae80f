"""The contact env: gymnasium's checker, the prior alone, and the reward's failure terms."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from lfdc.dsl.taskfile import load_task
from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.observation import contact_observation, remaining_turn
from lfdc.skills_lib.learned.spec import ContactSpec, contact_spec, learn_entries

EXAMPLES = {"transport": "examples/object_transport.yaml", "rotate": "examples/object_rotate.yaml"}


def spec_of(mode: str) -> ContactSpec:
    task = load_task(EXAMPLES[mode]).task
    return contact_spec(task, learn_entries(task)[0])


@pytest.mark.parametrize("mode", ["transport", "rotate"])
@pytest.mark.parametrize("prior", [True, False], ids=["residual", "direct"])
def test_the_env_passes_gymnasiums_checker(mode: str, prior: bool) -> None:
    check_env(ContactEnv(spec_of(mode), prior=prior), skip_render_check=True)


@pytest.mark.parametrize("mode", ["transport", "rotate"])
def test_the_prior_alone_moves_the_box_to_its_goal_where_random_wheels_do_not(mode: str) -> None:
    spec = spec_of(mode)
    results = {}
    for name, prior in (("prior", True), ("random", False)):
        env = ContactEnv(spec, prior=prior)
        env.action_space.seed(0)
        wins = 0
        for k in range(6):
            env.reset(options={"scene_seed": 500 + k})
            done, info = False, {}
            while not done:
                a = np.zeros(4) if prior else env.action_space.sample()
                _, _, term, trunc, info = env.step(a)
                done = term or trunc
            wins += bool(info["is_success"])
        results[name] = wins
    assert results["prior"] >= 3 > results["random"]


def test_the_same_scene_seed_gives_the_same_episode() -> None:
    env = ContactEnv(spec_of("transport"))
    runs = []
    for _ in range(2):
        obs, _ = env.reset(options={"scene_seed": 7})
        trace = [obs]
        for _ in range(10):
            trace.append(env.step(np.full(4, 0.3))[0])
        runs.append(np.stack(trace))
    np.testing.assert_array_equal(runs[0], runs[1])


def test_a_classifier_reward_without_a_classifier_is_refused() -> None:
    with pytest.raises(LfdcError, match="goal classifier"):
        ContactEnv(spec_of("transport"), reward="classifier")


def test_the_remaining_half_turn_reads_pi_at_the_start_and_small_past_the_target() -> None:
    assert remaining_turn(0.3, 0.3 + np.pi) == pytest.approx(np.pi)
    assert remaining_turn(0.3 + np.pi + 0.05, 0.3 + np.pi) == pytest.approx(-0.05)


def test_the_observation_does_not_change_when_the_whole_scene_is_turned() -> None:
    from lfdc.skills_lib.learned.observation import ContactGoal

    robots = np.array([[0.1, 0.0, 0.2], [0.12, 0.05, -0.1]])
    obj = np.array([0.0, 0.0, 0.3])
    goal = ContactGoal((0.3, 0.1), None, 0.09, (10.0, 10.0))
    a = 0.7
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    shift = np.array([5.0, 5.0])
    turned = ContactGoal(tuple(rot @ np.array(goal.goal_xy) + shift), None, 0.09, (10.0, 10.0))
    r2 = np.column_stack([robots[:, :2] @ rot.T + shift, robots[:, 2] + a])
    o2 = np.array([*(rot @ obj[:2] + shift), obj[2] + a])
    o1, o2v = contact_observation(robots, obj, goal), contact_observation(r2, o2, turned)
    np.testing.assert_allclose(np.delete(o1, 4), np.delete(o2v, 4), atol=1e-5)  # 4: wall clearance
