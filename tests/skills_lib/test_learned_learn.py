"""Learning a contact skill for real at tiny budgets: SAC improves, runs resume, bad files
are refused by name."""

from __future__ import annotations

import faulthandler
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lfdc.dsl.taskfile import load_task
from lfdc.errors import LfdcError
from lfdc.robot import DEFAULT_ROBOT
from lfdc.sim.groundtruth import truth_path_for
from lfdc.skills_lib.learned.checkpoint import CHECKPOINT_DIR, MODEL_FILE, REPLAY_FILE
from lfdc.skills_lib.learned.config import LearnConfig
from lfdc.skills_lib.learned.demos import load_demos, recovered_wheels
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.evaluate import evaluate, sb3_policy
from lfdc.skills_lib.learned.learn import train
from lfdc.skills_lib.learned.spec import ContactSpec, contact_spec, learn_entries

# One xdist worker runs this module: its module fixtures (demos, a checkpointed run) are built once.
pytestmark = pytest.mark.xdist_group("test_learned_learn")

# Tiny but real: one env in-process (no start-up of worker processes), small batches.
TINY = LearnConfig(
    reward="ik", vec="dummy", n_envs=1, batch_size=64, learning_starts=100, eval_scenes=2,
    checkpoint_every_s=3600.0, select_scenes=2,
)  # fmt: skip
SCENES = [500, 501, 502, 503]


@pytest.fixture(scope="module")
def spec() -> ContactSpec:
    task = load_task("examples/object_transport.yaml").task
    return contact_spec(task, learn_entries(task)[0])


@pytest.fixture(scope="module")
def demos(tmp_path_factory: pytest.TempPathFactory, demo_video) -> Path:
    folder = tmp_path_factory.mktemp("demos")
    video = demo_video("object_transport", 700_000)  # shared with test_learned_skill.py
    for src in (video, truth_path_for(video)):
        shutil.copyfile(src, folder / src.name.replace(video.stem, "object_transport_700000"))
    return folder


def test_wheel_speeds_are_recovered_from_poses_through_the_drive_model() -> None:
    before = np.array([[0.1, 0.1, 0.0], [0.3, 0.2, np.pi / 2]])
    # Robot 0 drives straight at 5 cm/s; robot 1 turns in place at 1 rad/s.
    after = np.array([[0.105, 0.1, 0.0], [0.3, 0.2, np.pi / 2 + 0.1]])
    wheels = recovered_wheels(before, after, 0.1, DEFAULT_ROBOT)
    half = DEFAULT_ROBOT.wheel_base_m / 2
    np.testing.assert_allclose(wheels, [[0.05, 0.05], [-half, half]], atol=1e-9)


def test_demos_are_read_from_the_video_through_the_compiler(spec: ContactSpec, demos: Path) -> None:
    transitions, sources = load_demos(
        demos, spec, reward="ik", prior=False, residual_scale=0.5, action_repeat=1
    )
    assert transitions is not None and len(sources) == 1
    assert sources[0].sha256 and len(transitions) > 30
    # The demo pushes the box forward: on average both wheels of both robots turn forwards.
    assert (transitions.actions.mean(axis=0) > 0).all()
    assert transitions.rewards.sum() > 0  # progress toward the goal


def test_a_short_sac_run_raises_the_return_over_a_random_policy(
    spec: ContactSpec, demos: Path, tmp_path: Path
) -> None:
    # Direct wheel control (no prior to lean on): what SAC learns is all its own. The last
    # policy is the one tested (no selection: with nothing succeeding yet it keeps the start).
    config = replace(TINY, prior=False, max_steps=1500, budget_s=600.0, select_scenes=0)
    result = train(spec, config, tmp_path / "run", demos_dir=demos)
    env = ContactEnv(spec, prior=False)
    learned = evaluate(env, sb3_policy(result.model), SCENES)
    env.action_space.seed(0)
    random = evaluate(env, lambda _obs: env.action_space.sample(), SCENES)
    standing = evaluate(env, None, SCENES)  # what the untrained policy (zero actions) does
    assert learned.mean_return > max(random.mean_return, standing.mean_return) + 0.05


def test_an_interrupted_run_resumes_from_its_checkpoint(
    spec: ContactSpec, demos: Path, tmp_path: Path
) -> None:
    run = tmp_path / "run"
    config = replace(TINY, max_steps=400, budget_s=600.0)

    def interrupt(steps: int, minutes: float, rate: float | None) -> None:
        if steps >= 250:
            raise KeyboardInterrupt

    with pytest.raises(LfdcError, match=r"interrupted after .* run the same command again"):
        train(spec, config, run, demos_dir=demos, on_progress=interrupt)
    assert (run / CHECKPOINT_DIR / MODEL_FILE).exists()
    result = train(spec, config, run, demos_dir=demos)
    assert result.resumed_from_steps is not None and 250 <= result.resumed_from_steps < 400
    assert result.env_steps == 400
    assert result.demo_transitions > 0
    # The validation-best policy (the start counts) is the one the run hands back.
    assert (run / "best.json").exists() and result.selected_at_steps is not None
    assert result.metrics()["selected_at_env_steps"] == result.selected_at_steps


def test_ctrl_c_between_two_env_processes_replies_stops_the_run(
    spec: ContactSpec, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Ctrl-C lands while the step results are read, after the first env's and before the
    # second's: SB3's own close would wait forever for the one already read.
    from stable_baselines3.common.vec_env import SubprocVecEnv

    calls = 0
    step_wait = SubprocVecEnv.step_wait

    def interrupted_step_wait(self: SubprocVecEnv):
        nonlocal calls
        calls += 1
        if calls < 120:
            return step_wait(self)
        self.remotes[0].recv()
        raise KeyboardInterrupt

    monkeypatch.setattr(SubprocVecEnv, "step_wait", interrupted_step_wait)
    config = replace(TINY, vec="subproc", n_envs=2, max_steps=1000, budget_s=600.0)
    faulthandler.dump_traceback_later(120, exit=True)  # a hang fails the run, not waits
    try:
        with pytest.raises(LfdcError, match=r"interrupted after .* run the same command again"):
            train(spec, config, tmp_path / "run")
    finally:
        faulthandler.cancel_dump_traceback_later()
    assert calls == 120
    assert (tmp_path / "run" / CHECKPOINT_DIR / MODEL_FILE).exists()


@pytest.mark.parametrize("damage", ["truncate", "edit"])
@pytest.mark.parametrize("name", [MODEL_FILE, REPLAY_FILE])
def test_a_damaged_checkpoint_is_refused_naming_the_file(
    spec: ContactSpec, tmp_path: Path, name: str, damage: str, checkpoint_run: Path
) -> None:
    run = tmp_path / "run"
    shutil.copytree(checkpoint_run, run)
    target = run / CHECKPOINT_DIR / name
    data = bytearray(target.read_bytes())
    if damage == "truncate":
        target.write_bytes(data[: len(data) // 2])
    else:
        data[len(data) // 2] ^= 0xFF
        target.write_bytes(bytes(data))
    with pytest.raises(LfdcError, match=rf"{name}: sha256 differs .* truncated or edited"):
        train(spec, replace(TINY, max_steps=300, budget_s=600.0), run)


@pytest.fixture(scope="module")
def checkpoint_run(spec: ContactSpec, tmp_path_factory: pytest.TempPathFactory) -> Path:
    run = tmp_path_factory.mktemp("ckpt") / "run"
    train(spec, replace(TINY, max_steps=150, budget_s=600.0, eval_scenes=1), run)
    return run
