"""Train the naive-SAC baseline with stable-baselines3 and evaluate a saved model.

Training is SB3's SAC with the paper's MLP (two layers of 64) on the family's env
(:func:`make_env`: the behaviour tasks' or colour sorting's), one gradient step per
``train_freq`` env steps (the gradient step, ~6-7 ms on this CPU, bounds the speed). A
model is one SB3 ``.zip`` with an lfdc manifest beside the weights (family, robots, the
budget in steps and wall time, hyper-parameters, versions, spaces and the weights' hash),
checked again on load.

Evaluation runs ``trials`` episodes of the deterministic policy on scenes ``seed + i``
(never a training scene, see :data:`~lfdc.runtime.baseline.env.TRAIN_SEED_BASE`) and judges
each with the shared success checks, giving the same report as ``lfdc eval``.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import time
import zipfile
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import lfdc
from lfdc.errors import LfdcError
from lfdc.files import atomic_write_bytes
from lfdc.runtime.baseline.env import (
    CONTROL_DT_S,
    TRAIN_SEED_BASE,
    TRAIN_SEED_SPAN,
    BehaviourEnv,
    ScaledObservation,
    check_family,
)
from lfdc.runtime.baseline.rewards import RewardWeights
from lfdc.runtime.baseline.sorting_env import FAMILY as SORTING
from lfdc.runtime.baseline.sorting_env import SortingEnv

if TYPE_CHECKING:
    from stable_baselines3 import SAC

    from lfdc.runtime.evaluate import EvalReport
    from lfdc.runtime.trial import TrialResult

MANIFEST_NAME = "lfdc_baseline.json"
MANIFEST_FORMAT = "lfdc-baseline-sac/1"
METHOD = "naive_sac"
BaselineEnv = BehaviourEnv | SortingEnv


@dataclass(frozen=True)
class TrainConfig:
    """What to train and SAC's hyper-parameters (SB3 defaults unless the paper says)."""

    family: str
    robots: int
    steps: int
    seed: int = 0
    net_arch: tuple[int, ...] = (64, 64)  # the paper's "two-layer MLP of 64 units each"
    train_freq: int = 4
    gradient_steps: int = 1
    batch_size: int = 256
    learning_rate: float = 3e-4
    gamma: float = 0.99
    buffer_size: int = 200_000
    # Uniform random actions first, to fill the buffer (capped at half of ``steps``).
    learning_starts: int = 1_000
    # SB3's default starts the entropy weight at 1, which outweighs this reward's per-step
    # differences (~0.05) for the whole of a short budget; start it at 0.1, still tuned.
    ent_coef: str = "auto_0.1"
    # Stop at this much training wall time even if ``steps`` are not done (the fair
    # baseline's budget is the method's learning time, not a step count); None: no limit.
    wall_budget_s: float | None = None
    # The leader's path (the reward's slots) in the observation: see BehaviourEnv.
    path_observation: bool = False

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["net_arch"] = list(self.net_arch)
        return d


@dataclass(frozen=True)
class BaselineManifest:
    """The lfdc side of a saved model: what it is, how it was trained, at what cost."""

    config: TrainConfig
    weights: RewardWeights
    train_wall_s: float
    env_steps: int
    episodes: int
    train_success_rate: float  # over the last (up to 100) training episodes
    observation_shape: tuple[int, ...]
    action_shape: tuple[int, ...]
    policy_sha256: str
    versions: dict[str, str] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "format": MANIFEST_FORMAT,
            "method": METHOD,
            "config": self.config.to_json(),
            "reward_weights": self.weights.to_json(),
            "budget": {
                "env_steps": self.env_steps,
                "train_wall_s": round(self.train_wall_s, 2),
                "episodes": self.episodes,
                "control_dt_s": CONTROL_DT_S,
            },
            "train_success_rate": round(self.train_success_rate, 4),
            "train_scene_seeds": [TRAIN_SEED_BASE, TRAIN_SEED_BASE + TRAIN_SEED_SPAN],
            "observation_shape": list(self.observation_shape),
            "observation_scale": make_env(self.config, self.weights).scale.tolist(),
            "action_shape": list(self.action_shape),
            "policy_sha256": self.policy_sha256,
            "versions": self.versions,
        }

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> BaselineManifest:
        cfg = dict(d["config"])
        cfg["net_arch"] = tuple(cfg["net_arch"])
        return cls(
            config=TrainConfig(**cfg),
            weights=RewardWeights(**d["reward_weights"]),
            train_wall_s=float(d["budget"]["train_wall_s"]),
            env_steps=int(d["budget"]["env_steps"]),
            episodes=int(d["budget"]["episodes"]),
            train_success_rate=float(d["train_success_rate"]),
            observation_shape=tuple(d["observation_shape"]),
            action_shape=tuple(d["action_shape"]),
            policy_sha256=str(d["policy_sha256"]),
            versions=dict(d.get("versions", {})),
        )


def make_env(config: TrainConfig, weights: RewardWeights | None = None) -> BaselineEnv:
    """The env ``config``'s family trains and is evaluated in."""
    check_family(config.family)
    if config.family == SORTING:
        return SortingEnv(config.robots, weights=weights)
    return BehaviourEnv(
        config.family, config.robots, weights=weights, path_observation=config.path_observation
    )


def _versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    return {
        "lfdc": lfdc.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
    }


def _policy_hash(archive: zipfile.ZipFile) -> str:
    return hashlib.sha256(archive.read("policy.pth")).hexdigest()


def train_baseline(
    config: TrainConfig,
    out: str | os.PathLike[str],
    *,
    weights: RewardWeights | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> BaselineManifest:
    """Train SAC for ``config.steps`` env steps and save the model (atomically) to ``out``.

    Deterministic for a given config on one machine: SB3 seeds torch, numpy and the env,
    and torch runs single-threaded (also the fastest setting on this CPU).
    """
    import torch
    from stable_baselines3 import SAC
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.logger import Logger

    if config.steps < 1:
        raise LfdcError(f"--steps must be positive, got {config.steps}")
    torch.set_num_threads(1)
    weights = weights or RewardWeights()
    env = make_env(config, weights)
    model = SAC(
        "MlpPolicy",
        ScaledObservation(env),
        learning_rate=config.learning_rate,
        buffer_size=config.buffer_size,
        learning_starts=min(config.learning_starts, max(1, config.steps // 2)),
        batch_size=config.batch_size,
        gamma=config.gamma,
        ent_coef=config.ent_coef,
        train_freq=config.train_freq,
        gradient_steps=config.gradient_steps,
        policy_kwargs={"net_arch": list(config.net_arch)},
        seed=config.seed,
        device="cpu",
        verbose=0,
    )

    deadline = None if config.wall_budget_s is None else time.perf_counter() + config.wall_budget_s

    class _Progress(BaseCallback):
        def _on_step(self) -> bool:
            if on_progress is not None and self.num_timesteps % 1000 == 0:
                on_progress(self.num_timesteps, config.steps)
            return deadline is None or time.perf_counter() < deadline

    # No log folder: without a logger of its own, SB3 makes an empty SB3-<date> folder in
    # /tmp on every learn().
    model.set_logger(Logger(folder=None, output_formats=[]))
    t0 = time.perf_counter()
    model.learn(total_timesteps=config.steps, callback=_Progress())
    wall = time.perf_counter() - t0
    successes = list(model.ep_success_buffer or ())
    buf = io.BytesIO()
    model.save(buf)
    with zipfile.ZipFile(buf, "a") as archive:
        manifest = BaselineManifest(
            config=config,
            weights=weights,
            train_wall_s=round(wall, 2),
            env_steps=int(model.num_timesteps),
            episodes=int(model._episode_num),
            train_success_rate=float(np.mean(successes)) if successes else 0.0,
            observation_shape=tuple(env.observation_space.shape or ()),
            action_shape=tuple(env.action_space.shape or ()),
            policy_sha256=_policy_hash(archive),
            versions=_versions(),
        )
        archive.writestr(MANIFEST_NAME, json.dumps(manifest.to_json(), indent=2))
    atomic_write_bytes(out, buf.getvalue())
    return manifest


def read_manifest(path: str | os.PathLike[str]) -> BaselineManifest:
    """The manifest of a saved baseline model, its weights' hash checked."""
    p = Path(path)
    try:
        with zipfile.ZipFile(p) as archive:
            if MANIFEST_NAME not in archive.namelist():
                raise LfdcError(f"{p}: not an lfdc baseline model (no {MANIFEST_NAME} inside)")
            raw = json.loads(archive.read(MANIFEST_NAME))
            if "policy.pth" not in archive.namelist():
                raise LfdcError(f"{p}: not an lfdc baseline model (no policy.pth inside)")
            digest = _policy_hash(archive)
    except (OSError, zipfile.BadZipFile) as exc:
        raise LfdcError(f"{p}: cannot read the model archive: {exc}") from None
    except ValueError as exc:  # json.JSONDecodeError, UnicodeDecodeError
        raise LfdcError(f"{p}: {MANIFEST_NAME}: not JSON: {exc}") from None
    if not isinstance(raw, dict):
        raise LfdcError(f"{p}: {MANIFEST_NAME}: not a JSON object")
    if raw.get("format") != MANIFEST_FORMAT:
        raise LfdcError(f"{p}: unknown model format {raw.get('format')!r}, want {MANIFEST_FORMAT}")
    try:
        manifest = BaselineManifest.from_json(raw)
    except KeyError as exc:
        raise LfdcError(f"{p}: {MANIFEST_NAME}: field {exc} missing") from None
    except (TypeError, ValueError, AttributeError) as exc:
        raise LfdcError(f"{p}: {MANIFEST_NAME}: a field has the wrong type: {exc}") from None
    if digest != manifest.policy_sha256:
        raise LfdcError(f"{p}: the weights do not match the manifest's hash (file corrupted?)")
    return manifest


def load_baseline(path: str | os.PathLike[str]) -> tuple[SAC, BaselineManifest, BaselineEnv]:
    """A saved model, its manifest and a fresh env whose spaces match the model's."""
    import torch
    from stable_baselines3 import SAC

    torch.set_num_threads(1)
    manifest = read_manifest(path)
    cfg = manifest.config
    env = make_env(cfg, manifest.weights)
    model = SAC.load(Path(path), device="cpu")
    for what, mine, theirs in (
        ("observation", env.observation_space.shape, model.observation_space.shape),
        ("action", env.action_space.shape, model.action_space.shape),
    ):
        if mine != theirs:
            raise LfdcError(
                f"{path}: the model's {what} space {theirs} does not fit the "
                f"{cfg.family} env with {cfg.robots} robots {mine}: retrain it"
            )
    return model, manifest, env


def run_episode(model: SAC, env: BaselineEnv, scene_seed: int, *, index: int = 0) -> TrialResult:
    """One deterministic episode on scene ``scene_seed``, judged by the shared checks."""
    from lfdc.runtime.trial import TrialResult

    t0 = time.perf_counter()
    obs, _ = env.reset(options={"scene_seed": scene_seed})
    episode_return = 0.0
    done = False
    while not done:
        action, _ = model.predict(obs / env.scale, deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        episode_return += reward
        done = terminated or truncated
    verdict = env.judge()
    metrics = {k: round(float(v), 5) for k, v in verdict.metrics.items()}
    metrics["episode_return"] = round(episode_return, 4)
    assert env.world is not None
    return TrialResult(
        index=index,
        scene_seed=scene_seed,
        robots=env.robots,
        outcome="success" if verdict.success else "failure",
        reason=verdict.reason,
        sim_time_s=round(env.world.time_s, 3),
        wall_s=round(time.perf_counter() - t0, 3),
        metrics=metrics,
    )


def evaluate_baseline(
    path: str | os.PathLike[str],
    *,
    trials: int = 30,
    seed: int = 0,
    on_result: Callable[[TrialResult], None] | None = None,
) -> EvalReport:
    """Evaluate a saved model on ``trials`` unseen scenes ``seed + i`` (as ``lfdc eval``)."""
    from lfdc.runtime.evaluate import EvalReport, trial_seed

    if trials < 1:
        raise LfdcError(f"--trials must be positive, got {trials}")
    if seed + trials > TRAIN_SEED_BASE and seed < TRAIN_SEED_BASE + TRAIN_SEED_SPAN:
        raise LfdcError(
            f"evaluation scenes {seed}..{seed + trials - 1} overlap the training scenes "
            f"{TRAIN_SEED_BASE}..{TRAIN_SEED_BASE + TRAIN_SEED_SPAN - 1}: pick another --seed"
        )
    model, manifest, env = load_baseline(path)
    t0 = time.perf_counter()
    results = []
    for i in range(trials):
        results.append(run_episode(model, env, trial_seed(seed, i), index=i))
        if on_result is not None:
            on_result(results[-1])
    cfg = manifest.config
    return EvalReport(
        task=f"{METHOD}:{cfg.family}",
        family=cfg.family,
        seed=seed,
        robots=cfg.robots,
        trials=results,
        wall_s=time.perf_counter() - t0,
        workers=1,
        task_file=str(path),
        extra={"method": METHOD, "model": manifest.to_json()},
    )


__all__ = [
    "MANIFEST_NAME",
    "BaselineManifest",
    "TrainConfig",
    "evaluate_baseline",
    "load_baseline",
    "make_env",
    "read_manifest",
    "run_episode",
    "train_baseline",
]
