"""A learned skill's folder: the policy, the learning curve and a manifest that lists them.

The manifest follows the skill store's layout (learned.md section 3): name, version, kind,
signature, observation and action spec, demos with their sha256, metrics, library versions
and ``files`` {relative path: sha256}. Until the store lands, :func:`store_skill` adds the
folder under ``<root>/<name>@<version>/`` itself: assembled in a temporary folder beside
it and renamed into place under the first free version, never over an existing one.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.integrity import (
    hash_files,
    library_versions,
    read_manifest,
    verify_files,
    write_manifest,
)
from lfdc.skills_lib.learned.learn import CURVE_FILE, LearnResult
from lfdc.skills_lib.learned.observation import observation_size

MANIFEST_FILE = "manifest.json"
POLICY_FILE = "policy.pth"
SKILL_FORMAT = "lfdc-skill/1"
ENV_SKILLS = "LFDC_SKILLS"
FOLDER_MODE = 0o755  # mkdtemp makes 0o700; a stored skill is readable like any file


def default_skills_root() -> Path:
    """``$LFDC_SKILLS``, else the per-user data folder (``$XDG_DATA_HOME/lfdc/skills``)."""
    if os.environ.get(ENV_SKILLS):
        return Path(os.environ[ENV_SKILLS])
    data = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(data) / "lfdc" / "skills"


def skill_manifest(
    result: LearnResult, name: str, version: int, files: dict[str, str]
) -> dict[str, Any]:
    """The manifest of a learned contact skill (see the module docstring)."""
    spec, config = result.spec, result.config
    return {
        "format": SKILL_FORMAT,
        "name": name,
        "version": version,
        "kind": "learned",
        "signature": {
            "goal_types": ["object_pose"],
            "robots_min": spec.robots,
            "robots_max": spec.robots,
            "entity_kinds": ["object", "zone"] if spec.mode == "transport" else ["object"],
            "roles": ["pushers"],
        },
        "observation": {
            "shape": [observation_size(spec.robots)],
            "function": "contact_observation",
        },
        "action": {
            "shape": [2 * spec.robots],
            "low": -1.0,
            "high": 1.0,
            "prior": config.prior,
            "residual_scale": config.residual_scale,
            "action_repeat": config.action_repeat,
        },
        "contact": spec.to_json(),
        "learn_config": config.to_json(),
        "demos": [
            {"path": str(d.path), "sha256": d.sha256, "transitions": d.transitions}
            for d in result.demos
        ],
        "metrics": result.metrics(),
        "versions": library_versions(),
        "files": files,
    }


def _assemble(result: LearnResult, folder: Path) -> list[str]:
    result.model.policy.save(folder / POLICY_FILE)
    names = [POLICY_FILE]
    if result.run_dir is not None and (result.run_dir / CURVE_FILE).exists():
        shutil.copyfile(result.run_dir / CURVE_FILE, folder / CURVE_FILE)
        names.append(CURVE_FILE)
    return names


def store_skill(
    result: LearnResult,
    root: Path,
    name: str,
    version: int,
    extra_files: dict[str, Path] | None = None,
) -> Path:
    """Write the skill into ``root/<name>@<v>`` for the first free ``v >= version``."""
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=root))
    tmp.chmod(FOLDER_MODE)
    try:
        names = _assemble(result, tmp)
        for rel, src in (extra_files or {}).items():
            shutil.copyfile(src, tmp / rel)
            names.append(rel)
        for v in range(version, version + 1000):
            final = root / f"{name}@{v}"
            if final.exists():
                continue
            write_manifest(
                tmp / MANIFEST_FILE, skill_manifest(result, name, v, hash_files(tmp, names))
            )
            try:
                tmp.rename(final)  # atomic; fails if another process took this version
            except OSError:
                continue
            return final
        raise LfdcError(f"{root}: no free version for skill '{name}'")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def verified_manifest(folder: Path) -> dict[str, Any]:
    """A stored skill's manifest after checking every file it lists."""
    path = folder / MANIFEST_FILE
    manifest = read_manifest(path)
    if manifest.get("format") != SKILL_FORMAT or manifest.get("kind") != "learned":
        raise LfdcError(f"{path}: not a learned lfdc skill (format {manifest.get('format')!r})")
    verify_files(folder, manifest["files"], path)
    return manifest


__all__ = [
    "MANIFEST_FILE",
    "POLICY_FILE",
    "default_skills_root",
    "skill_manifest",
    "store_skill",
    "verified_manifest",
]
