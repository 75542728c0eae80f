"""A learned skill's folder and manifest, stored through the skill store.

The folder holds the policy (SB3's policy save), the learning curve and, when the reward
used it, the goal classifier's files; the manifest (:class:`~lfdc.skills_lib.manifest.SkillManifest`)
carries the signature the registry needs, the observation and action spaces, the demos'
sha256, the metrics, and in ``details`` what the runtime skill needs to act as the env did
(prior on, residual scale, action repeat, the contact spec). The store hashes every file,
writes the manifest and renames the folder into place under the first free version.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any

from lfdc.skills_lib.learned.learn import CURVE_FILE, LearnResult
from lfdc.skills_lib.learned.observation import observation_size
from lfdc.skills_lib.manifest import DemoRecord, SkillManifest, SkillSignature, SpaceSpec
from lfdc.skills_lib.store import SkillStore, StoredSkill

POLICY_FILE = "policy.pth"
DETAILS_FORMAT = "lfdc-learned-contact/1"  # what ``details`` holds; LearnedSkill checks it


def skill_manifest(result: LearnResult, name: str, version: int) -> SkillManifest:
    """The manifest of a learned contact skill (``files`` are filled in by the store)."""
    spec, config = result.spec, result.config
    n = spec.robots
    return SkillManifest(
        name=name,
        version=version,
        kind="learned",
        description=f"{spec.mode} with SAC (multi-robot heads) over the PD prior"
        if config.prior
        else f"{spec.mode} with SAC (multi-robot heads), direct wheel control",
        signature=SkillSignature(
            goal_types=["object_pose"],
            robots_min=n,
            robots_max=n,
            entity_kinds=["object", "zone"] if spec.mode == "transport" else ["object"],
            roles=["pushers"],
            per_robot=False,
        ),
        observation=SpaceSpec(
            shape=[observation_size(n)],
            description="lfdc.skills_lib.learned.observation.contact_observation",
        ),
        action=SpaceSpec(
            shape=[2 * n],
            low=-1.0,
            high=1.0,
            description="(left, right) per robot; a residual over the prior when details.prior",
        ),
        demos=[DemoRecord(path=str(d.path), sha256=d.sha256) for d in result.demos],
        metrics=result.metrics(),
        details={
            "format": DETAILS_FORMAT,
            "prior": config.prior,
            "residual_scale": config.residual_scale,
            "action_repeat": config.action_repeat,
            "contact": spec.to_json(),
            "learn_config": config.to_json(),
            "demo_transitions": {str(d.path): d.transitions for d in result.demos},
        },
    )


def store_skill(
    result: LearnResult,
    store: SkillStore,
    name: str,
    version: int,
    extra_files: dict[str, Path] | None = None,
) -> StoredSkill:
    """Assemble the skill's folder and add it to ``store`` (as ``version`` if free, else the next)."""
    with tempfile.TemporaryDirectory(prefix=f".{name}-") as tmp:
        folder = Path(tmp)
        result.model.policy.save(folder / POLICY_FILE)
        if result.run_dir is not None and (result.run_dir / CURVE_FILE).exists():
            shutil.copyfile(result.run_dir / CURVE_FILE, folder / CURVE_FILE)
        for rel, src in (extra_files or {}).items():
            shutil.copyfile(src, folder / rel)
        return store.add(folder, skill_manifest(result, name, version))


def details_of(manifest: SkillManifest) -> dict[str, Any]:
    """The learned-contact part of a manifest (empty when it is some other learned skill)."""
    details = manifest.details
    return details if details.get("format") == DETAILS_FORMAT else {}


__all__ = ["POLICY_FILE", "details_of", "skill_manifest", "store_skill"]
