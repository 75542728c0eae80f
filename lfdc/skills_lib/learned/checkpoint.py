"""A training run's checkpoint: the SAC model, its replay buffer and where the run stood.

Written as a whole or not at all (a fresh folder renamed over the old one); every file's
sha256 is in ``checkpoint.json`` and is checked before SB3 unpickles anything, so a
truncated or edited checkpoint is refused with a message naming the file.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.integrity import (
    hash_files,
    read_manifest,
    verify_files,
    write_manifest,
)

if TYPE_CHECKING:
    from stable_baselines3 import SAC
    from stable_baselines3.common.vec_env import VecEnv

CHECKPOINT_DIR = "checkpoint"
CHECKPOINT_MANIFEST = "checkpoint.json"
MODEL_FILE = "model.zip"
REPLAY_FILE = "replay.pkl"
CHECKPOINT_FORMAT = "lfdc-learn-checkpoint/1"


@dataclass(frozen=True)
class RunState:
    """Where a run stood when it was checkpointed."""

    env_steps: int
    wall_s: float
    episodes: int
    run_key: str

    def to_json(self) -> dict[str, Any]:
        return {
            "env_steps": self.env_steps,
            "wall_s": round(self.wall_s, 2),
            "episodes": self.episodes,
            "run_key": self.run_key,
        }


def save_checkpoint(run_dir: Path, model: SAC, state: RunState) -> Path:
    """Write the checkpoint of ``model`` into ``run_dir/checkpoint`` (atomically, as a folder)."""
    final = run_dir / CHECKPOINT_DIR
    fresh = run_dir / f"{CHECKPOINT_DIR}.new"
    old = run_dir / f"{CHECKPOINT_DIR}.old"
    shutil.rmtree(fresh, ignore_errors=True)
    fresh.mkdir(parents=True)
    model.save(fresh / MODEL_FILE)
    model.save_replay_buffer(fresh / REPLAY_FILE)
    manifest = {
        "format": CHECKPOINT_FORMAT,
        **state.to_json(),
        "files": hash_files(fresh, [MODEL_FILE, REPLAY_FILE]),
    }
    write_manifest(fresh / CHECKPOINT_MANIFEST, manifest)
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        final.rename(old)
    fresh.rename(final)
    shutil.rmtree(old, ignore_errors=True)
    return final


def has_checkpoint(run_dir: Path) -> bool:
    return (run_dir / CHECKPOINT_DIR / CHECKPOINT_MANIFEST).exists()


def load_checkpoint(run_dir: Path, env: VecEnv, run_key: str) -> tuple[SAC, RunState]:
    """The checkpointed model (bound to ``env``) and its state, every file's hash checked."""
    from lfdc.skills_lib.learned.sac import WarmupSAC

    folder = run_dir / CHECKPOINT_DIR
    manifest_path = folder / CHECKPOINT_MANIFEST
    manifest = read_manifest(manifest_path)
    if manifest.get("format") != CHECKPOINT_FORMAT:
        raise LfdcError(f"{manifest_path}: unknown checkpoint format {manifest.get('format')!r}")
    if manifest.get("run_key") != run_key:
        raise LfdcError(
            f"{manifest_path}: the checkpoint is of a run with other settings; "
            "delete the run folder to start afresh"
        )
    verify_files(folder, manifest["files"], manifest_path)
    model = WarmupSAC.load(folder / MODEL_FILE, env=env, device="cpu")
    model.load_replay_buffer(folder / REPLAY_FILE)
    state = RunState(
        int(manifest["env_steps"]), float(manifest["wall_s"]), int(manifest["episodes"]), run_key
    )
    return model, state


__all__ = [
    "CHECKPOINT_DIR",
    "MODEL_FILE",
    "REPLAY_FILE",
    "RunState",
    "has_checkpoint",
    "load_checkpoint",
    "save_checkpoint",
]
