"""The trainer's aids, each on real parts: the compiled-demo cache, the hard-scene pool
and the critic warm-up."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from lfdc.dsl.taskfile import load_task
from lfdc.sim.demonstrators.record import record_demo
from lfdc.skills_lib.learned.compiled import COMPILE_CACHE_FORMAT, compile_demo
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.spec import ContactSpec, contact_spec, learn_entries
from lfdc.skills_lib.manifest import sha256_file


@pytest.fixture(scope="module")
def spec() -> ContactSpec:
    task = load_task("examples/object_transport.yaml").task
    return contact_spec(task, learn_entries(task)[0])


def test_a_compiled_demo_is_cached_and_a_torn_entry_is_compiled_again(tmp_path: Path) -> None:
    video = tmp_path / "object_transport_700000.mp4"
    record_demo("object_transport", 700_000, None, video)
    cache = tmp_path / "compiled"
    entry = cache / f"{sha256_file(video)[:32]}-{COMPILE_CACHE_FORMAT}.pkl"
    cache.mkdir()
    entry.write_bytes(b"torn")  # a half-written entry from a killed run
    first = compile_demo(video, cache)
    assert entry.stat().st_size > 1000  # compiled again and stored
    again = compile_demo(video, cache)  # from the cache: the same tracks
    np.testing.assert_array_equal(again.tracks.robots[0].x, first.tracks.robots[0].x)
    assert [k.id for k in again.task.keypoints] == [k.id for k in first.task.keypoints]


def test_the_env_draws_pool_scenes_at_the_pool_fraction(spec: ContactSpec) -> None:
    pool = (1_000_123, 1_000_456)
    drawn = []
    for fraction in (1.0, 0.0):
        env = ContactEnv(spec, scene_pool=pool, pool_fraction=fraction)
        env.reset(seed=3)
        drawn.append({env.reset()[1]["scene_seed"] for _ in range(12)})
    assert drawn[0] <= set(pool)
    assert not drawn[1] & set(pool)
    # An explicit scene is always played, whatever the pool.
    env = ContactEnv(spec, scene_pool=pool, pool_fraction=1.0)
    assert env.reset(options={"scene_seed": 77})[1]["scene_seed"] == 77


def test_the_critic_learns_while_the_actor_is_held(spec: ContactSpec) -> None:
    from lfdc.skills_lib.learned.policy import MultiRobotSACPolicy
    from lfdc.skills_lib.learned.sac import WarmupSAC

    def snapshot(module: torch.nn.Module) -> list[torch.Tensor]:
        return [p.detach().clone() for p in module.parameters()]

    model = WarmupSAC(
        MultiRobotSACPolicy, ContactEnv(spec), learning_starts=50, batch_size=32,
        actor_warmup_steps=10_000, seed=0, device="cpu", ent_coef="auto_0.05",
    )  # fmt: skip
    actor, critic = snapshot(model.actor), snapshot(model.critic)
    ent = model.log_ent_coef.detach().clone()
    model.learn(total_timesteps=120)
    assert all(torch.equal(a, b) for a, b in zip(actor, snapshot(model.actor), strict=True))
    assert torch.equal(ent, model.log_ent_coef.detach())
    assert not all(torch.equal(a, b) for a, b in zip(critic, snapshot(model.critic), strict=True))
    model.actor_warmup_steps = 0  # the warm-up over: the actor moves
    model.learn(total_timesteps=40, reset_num_timesteps=False)
    assert not all(torch.equal(a, b) for a, b in zip(actor, snapshot(model.actor), strict=True))


def test_the_full_reward_reads_c_of_the_rendered_frame(spec: ContactSpec) -> None:
    from lfdc.skills_lib.learned.classifier_reward import ClassifierScorer
    from lfdc.skills_lib.learned.goal_classifier import GoalClassifier, build_network

    torch.manual_seed(0)  # an untrained but real CNN: what is tested is the plumbing
    clf = GoalClassifier(build_network(64), 0.12, 64, 0.9, "zone", "object_transport")
    scorer = ClassifierScorer(clf, spec)
    rewards = {}
    for mode in ("full", "ik"):
        env = ContactEnv(spec, reward=mode, scorer=scorer)
        env.reset(options={"scene_seed": 5})
        rewards[mode] = env.step(np.zeros(4, dtype=np.float32))[1]
    p = scorer(env.world.state())  # the same frame: the same scene after the same step
    assert 0.0 < p < 1.0
    assert rewards["full"] - rewards["ik"] == pytest.approx(spec.w1_classifier * p, abs=1e-6)


def test_selection_scenes_are_a_plain_sample_of_the_screened_ones(spec: ContactSpec) -> None:
    """Selection sees failed and passed scenes in their natural proportion (an enriched
    1:2 split kept policies that traded common scenes for rare ones), never a trained one."""
    from lfdc.skills_lib.learned.scenes import prior_succeeds, screen_scenes

    screened = screen_scenes(spec, 16, seed=3, select=8)
    env = ContactEnv(spec, reward="ik", prior=True)
    assert len(screened.select) == 8
    assert not set(screened.select) & set(screened.train_hard)
    assert all(not prior_succeeds(env, s) for s in screened.train_hard)
    assert all(not prior_succeeds(env, s) for s in screened.select_hard)
    assert all(prior_succeeds(env, s) for s in screened.select_easy)
    again = screen_scenes(spec, 16, seed=3, select=8)
    assert again == screened
