"""Learn a contact skill with SAC, fast on a 2-core CPU, resumably.

One gradient step costs several milliseconds here and bounds everything, so the trainer
spends them where the field says they pay (FINDINGS.md): the policy is a residual over
the PD prior (it starts as good as the prior), the demos' transitions are half of every
batch (RLPD), two envs step on the two cores while the learner updates. The run writes a
checkpoint every ``checkpoint_every_s`` and on Ctrl-C; a rerun with the same settings
resumes from it, budget included. The learning curve goes to ``curve.csv``; SB3's own
scalars to ``sb3/progress.csv`` (TensorBoard too when it is installed).
"""

from __future__ import annotations

import csv
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.checkpoint import (
    RunState,
    has_checkpoint,
    load_checkpoint,
    save_checkpoint,
)
from lfdc.skills_lib.learned.config import LearnConfig
from lfdc.skills_lib.learned.demos import DemoSource, load_demos
from lfdc.skills_lib.learned.env import ContactEnv
from lfdc.skills_lib.learned.evaluate import (
    EVAL_SEED_BASE,
    VALIDATION_SEED_BASE,
    EvalResult,
    evaluate,
    sb3_policy,
)
from lfdc.skills_lib.learned.scenes import ScreenedScenes, screen_scenes
from lfdc.skills_lib.learned.selection import BestPolicy
from lfdc.skills_lib.learned.spec import ContactSpec, RewardMode

if TYPE_CHECKING:
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecEnv

CURVE_FILE = "curve.csv"
CURVE_EVERY_S = 10.0  # a learning-curve row this often (wall clock)
SUCCESS_WINDOW = 20  # the progress bar's success rate: over the last this many episodes
Progress = Callable[[int, float, float | None], None]  # env steps, minutes, success rate


class LearningInterrupted(LfdcError):
    """Ctrl-C while learning: the checkpoint is saved, and the same command resumes it."""


@dataclass
class LearnResult:
    """What a run produced: the model, its scores and where they came from."""

    model: Any
    spec: ContactSpec
    config: LearnConfig
    env_steps: int
    wall_s: float
    episodes: int
    evaluation: EvalResult
    prior_evaluation: EvalResult | None
    demos: list[DemoSource] = field(default_factory=list)
    demo_transitions: int = 0
    resumed_from_steps: int | None = None
    run_dir: Path | None = None
    selected_at_steps: int | None = None  # the validation-best policy's env steps
    screened: ScreenedScenes | None = None  # the prior's training scenes, when screened

    def metrics(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "env_steps": self.env_steps,
            "train_wall_s": round(self.wall_s, 1),
            "episodes": self.episodes,
            "demo_transitions": self.demo_transitions,
            "eval_scene_seeds": [EVAL_SEED_BASE, EVAL_SEED_BASE + self.evaluation.trials - 1],
            "eval": self.evaluation.to_json(),
            "selected_at_env_steps": self.selected_at_steps,
        }
        if self.screened is not None:
            out["screened_scenes"] = self.screened.to_json()
        if self.prior_evaluation is not None:
            out["prior_alone_eval"] = self.prior_evaluation.to_json()
        return out


def make_env(
    spec: ContactSpec,
    config: LearnConfig,
    scorer_dir: Path | None = None,
    scene_pool: tuple[int, ...] = (),
) -> ContactEnv:
    """The env of ``spec`` with ``config``'s reward, prior and action repeat (picklable);
    ``scene_pool``: training scenes to over-sample (scenes.py)."""
    scorer = None
    if config.reward in ("full", "classifier"):
        from lfdc.skills_lib.learned.classifier_reward import load_scorer

        if scorer_dir is None:
            raise LfdcError(f"--reward {config.reward} needs a trained goal classifier")
        scorer = load_scorer(scorer_dir, spec)
    return ContactEnv(
        spec,
        reward=config.reward,
        prior=config.prior,
        residual_scale=config.residual_scale,
        action_repeat=config.action_repeat,
        scorer=scorer,
        scene_pool=scene_pool,
        pool_fraction=config.hard_fraction,
    )


def judging_env(spec: ContactSpec, config: LearnConfig) -> ContactEnv:
    """The env that scores a policy: ``config``'s prior and action repeat, episodes ended
    on the tracked goal held (as the runtime skill ends), never on C(I): a success is the
    family's check either way, and rendering every frame for C would cost ~20 ms a step."""
    reward: RewardMode = "ik" if config.reward in ("full", "classifier") else config.reward
    return make_env(spec, replace(config, reward=reward))


def _vec_env(
    spec: ContactSpec, config: LearnConfig, scorer_dir: Path | None, pool: tuple[int, ...]
) -> VecEnv:
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    cls = SubprocVecEnv if config.vec == "subproc" and config.n_envs > 1 else DummyVecEnv
    return make_vec_env(
        partial(make_env, spec, config, scorer_dir, pool),
        n_envs=config.n_envs,
        seed=config.seed,
        vec_env_cls=cls,
    )


def _close_without_waiting(env: VecEnv) -> None:
    """Close ``env`` after learning stopped on an exception: its step processes are
    stopped, not asked to close.

    SB3's ``SubprocVecEnv.close`` first reads every pending step result when a step was
    under way, but one interrupted between two reads (Ctrl-C) has taken some of them
    already, and it then waits forever for a result that will never come (its processes
    wait for their next command).
    """
    from stable_baselines3.common.vec_env import SubprocVecEnv

    if not isinstance(env, SubprocVecEnv) or env.closed:
        env.close()
        return
    for process in env.processes:
        process.terminate()
    for process in env.processes:
        process.join()
    for remote in env.remotes:
        remote.close()
    env.closed = True


def _new_model(env: VecEnv, config: LearnConfig) -> SAC:
    from lfdc.skills_lib.learned.buffer import DemoMixReplayBuffer
    from lfdc.skills_lib.learned.policy import MultiRobotSACPolicy
    from lfdc.skills_lib.learned.sac import WarmupSAC

    return WarmupSAC(
        MultiRobotSACPolicy,
        env,
        learning_rate=config.learning_rate,
        buffer_size=config.buffer_size,
        learning_starts=config.learning_starts,
        actor_warmup_steps=config.actor_warmup_steps,
        batch_size=config.batch_size,
        gamma=config.gamma,
        ent_coef=config.ent_coef,
        train_freq=config.train_freq,
        gradient_steps=config.gradient_steps,
        replay_buffer_class=DemoMixReplayBuffer,
        replay_buffer_kwargs={"demo_fraction": config.demo_fraction},
        policy_kwargs={
            "net_arch": list(config.net_arch),
            "critic_layer_norm": config.critic_layer_norm,
        },
        seed=config.seed,
        device="cpu",
        verbose=0,
    )


def _set_logger(model: SAC, run_dir: Path) -> None:
    from stable_baselines3.common.logger import configure

    formats = ["csv"]
    try:
        import tensorboard  # noqa: F401

        formats.append("tensorboard")
    except ImportError:
        pass
    model.set_logger(configure(str(run_dir / "sb3"), formats))


class _Budget:
    """The run's clock and counters, carried over from a checkpoint."""

    def __init__(self, config: LearnConfig, state: RunState | None, run_key: str) -> None:
        self.config = config
        self.run_key = run_key
        self.wall_before = state.wall_s if state else 0.0
        self.episodes = state.episodes if state else 0
        self.t0 = time.perf_counter()
        self.successes: deque[bool] = deque(maxlen=SUCCESS_WINDOW)

    def wall_s(self) -> float:
        return self.wall_before + time.perf_counter() - self.t0

    def spent(self, steps: int) -> bool:
        over_steps = self.config.max_steps is not None and steps >= self.config.max_steps
        return over_steps or self.wall_s() >= self.config.budget_s

    def success_rate(self) -> float | None:
        return float(np.mean(self.successes)) if self.successes else None

    def state(self, steps: int) -> RunState:
        return RunState(steps, self.wall_s(), self.episodes, self.run_key)


def _callback(
    model: SAC, budget: _Budget, run_dir: Path, on_progress: Progress | None, best: BestPolicy
) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    curve = run_dir / CURVE_FILE
    new_curve = not curve.exists()

    class _Watch(BaseCallback):
        def _on_training_start(self) -> None:
            self.last_ckpt = self.last_row = self.last_select = time.perf_counter()
            if best.score is None:
                best.offer(model, self.num_timesteps)  # the policy SAC starts from
            if new_curve:
                with curve.open("w", newline="") as fh:
                    csv.writer(fh).writerow(
                        ["env_steps", "wall_s", "episodes", "train_success_rate"]
                    )

        def _on_step(self) -> bool:
            for done, info in zip(self.locals["dones"], self.locals["infos"], strict=True):
                if done:
                    budget.episodes += 1
                    budget.successes.append(bool(info.get("is_success", False)))
            now = time.perf_counter()
            steps = self.num_timesteps
            if now - self.last_row >= CURVE_EVERY_S:
                self.last_row = now
                rate = budget.success_rate()
                with curve.open("a", newline="") as fh:
                    csv.writer(fh).writerow(
                        [
                            steps,
                            round(budget.wall_s(), 1),
                            budget.episodes,
                            "" if rate is None else round(rate, 3),
                        ]
                    )
            if on_progress is not None:
                on_progress(steps, budget.wall_s() / 60.0, budget.success_rate())
            if now - self.last_select >= budget.config.select_every_s:
                self.last_select = now
                best.offer(model, steps)
            if now - self.last_ckpt >= budget.config.checkpoint_every_s:
                self.last_ckpt = now
                save_checkpoint(run_dir, model, budget.state(steps))
            return not budget.spent(steps)

    return _Watch()


def train(
    spec: ContactSpec,
    config: LearnConfig,
    run_dir: Path,
    *,
    demos_dir: Path | None = None,
    scorer_dir: Path | None = None,
    on_progress: Progress | None = None,
    compile_cache: Path | None = None,
) -> LearnResult:
    """Train (or resume) a contact skill in ``run_dir`` until the budget is spent
    (``compile_cache``: a folder of compiled demos shared between runs)."""
    import torch

    torch.set_num_threads(1)  # the fastest setting here; the envs have the other core
    run_dir.mkdir(parents=True, exist_ok=True)
    run_key = config.run_key(spec.to_json())
    demo, sources = None, []
    if config.demos and demos_dir is not None:
        demo, sources = load_demos(
            demos_dir,
            spec,
            reward=config.reward,
            prior=config.prior,
            residual_scale=config.residual_scale,
            action_repeat=config.action_repeat,
            cache_dir=run_dir / "demos",
            limit=config.demo_limit,
            compile_cache=compile_cache,
            scorer_dir=scorer_dir,
        )
    screened, select_seeds = _selection_scenes(spec, config)
    pool = screened.train_hard if screened is not None else ()
    env = _vec_env(spec, config, scorer_dir, pool)
    try:
        state = None
        if has_checkpoint(run_dir):
            model, state = load_checkpoint(run_dir, env, run_key)
        else:
            model = _new_model(env, config)
        model.replay_buffer.set_demos(demo)  # type: ignore[union-attr]
        _set_logger(model, run_dir)
        budget = _Budget(config, state, run_key)
        best = BestPolicy(judging_env(spec, config), config, run_dir, select_seeds)
        if not budget.spent(model.num_timesteps):
            try:
                model.learn(
                    total_timesteps=10**9,
                    callback=_callback(model, budget, run_dir, on_progress, best),
                    reset_num_timesteps=state is None,
                )
            except KeyboardInterrupt:
                save_checkpoint(run_dir, model, budget.state(model.num_timesteps))
                raise LearningInterrupted(
                    f"interrupted after {model.num_timesteps} env steps; the checkpoint is in "
                    f"{run_dir}: run the same command again to resume"
                ) from None
        save_checkpoint(run_dir, model, budget.state(model.num_timesteps))
        best.offer(model, model.num_timesteps)
        best.restore(model)
    except BaseException:  # Ctrl-C or a failure, maybe mid-step: SB3's close could wait
        _close_without_waiting(env)
        raise
    env.close()
    result = _finish(model, spec, config, budget, run_dir, sources, demo, state)
    result.selected_at_steps = best.env_steps
    result.screened = screened
    return result


def _selection_scenes(
    spec: ContactSpec, config: LearnConfig
) -> tuple[ScreenedScenes | None, list[int]]:
    """Screened training scenes (when ``hard_scenes``) and the scenes that pick the policy."""
    if config.hard_scenes <= 0:
        return None, [VALIDATION_SEED_BASE + i for i in range(config.select_scenes)]
    screened = screen_scenes(spec, config.hard_scenes, config.seed)
    return screened, screened.select


def _finish(
    model: SAC,
    spec: ContactSpec,
    config: LearnConfig,
    budget: _Budget,
    run_dir: Path,
    sources: list[DemoSource],
    demo: Any,
    state: RunState | None,
) -> LearnResult:
    seeds = [EVAL_SEED_BASE + i for i in range(config.eval_scenes)]
    env = judging_env(spec, config)
    evaluation = evaluate(env, sb3_policy(model), seeds)
    prior_eval = evaluate(env, None, seeds) if config.prior else None
    return LearnResult(
        model=model,
        spec=spec,
        config=config,
        env_steps=int(model.num_timesteps),
        wall_s=budget.wall_s(),
        episodes=budget.episodes,
        evaluation=evaluation,
        prior_evaluation=prior_eval,
        demos=sources,
        demo_transitions=0 if demo is None else len(demo),
        resumed_from_steps=None if state is None else state.env_steps,
        run_dir=run_dir,
    )


__all__ = ["CURVE_FILE", "LearnResult", "LearningInterrupted", "judging_env", "make_env", "train"]
