"""Learned skills that travel with a job instead of being read from a store on the worker.

A registry's learned skill points at its store folder (``metadata["path"]``), which a
cluster node does not have. :func:`pack_registry` copies the files of the skills a task runs
into the specs themselves (they go through Ray's object store with the task);
:func:`unpack_registry` writes them, once per process, to a local folder named by their
hash and points the specs there. The skill still checks every file against its manifest.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path

from lfdc.skills_lib.registry import SkillRegistry, SkillSpec

FILES_KEY = "files"  # metadata key holding {relative path: bytes} of a packed skill


def pack_registry(registry: SkillRegistry, refs: Iterable[str]) -> SkillRegistry:
    """A copy of ``registry`` whose learned skills among ``refs`` carry their files."""
    wanted = set(refs)
    packed = SkillRegistry()
    for spec in registry:
        path = spec.metadata.get("path")
        if spec.kind == "learned" and spec.id in wanted and path is not None:
            folder = Path(path)
            files = {
                p.relative_to(folder).as_posix(): p.read_bytes()
                for p in sorted(folder.rglob("*"))
                if p.is_file()
            }
            spec = replace(spec, metadata={**spec.metadata, FILES_KEY: files, "path": None})
        packed.register(spec)
    return packed


def _materialise(spec: SkillSpec) -> SkillSpec:
    files: dict[str, bytes] = spec.metadata[FILES_KEY]
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + hashlib.sha256(files[name]).digest())
    root = Path(tempfile.gettempdir()) / f"lfdc-skills-{os.getuid()}"
    folder = root / f"{spec.name}@{spec.version}-{digest.hexdigest()[:16]}"
    if not folder.is_dir():
        root.mkdir(parents=True, exist_ok=True)
        staging = Path(tempfile.mkdtemp(prefix=".unpack-", dir=root))
        for name, data in files.items():
            (staging / name).parent.mkdir(parents=True, exist_ok=True)
            (staging / name).write_bytes(data)
        try:
            staging.rename(folder)  # atomic: a folder is whole or absent
        except OSError:  # another process of this node unpacked it first
            import shutil

            shutil.rmtree(staging, ignore_errors=True)
    metadata = {k: v for k, v in spec.metadata.items() if k != FILES_KEY}
    return replace(spec, metadata={**metadata, "path": str(folder)})


def unpack_registry(registry: SkillRegistry | None) -> SkillRegistry | None:
    """``registry`` with every packed skill written to this machine (unchanged if none)."""
    if registry is None or not any(FILES_KEY in spec.metadata for spec in registry):
        return registry
    return SkillRegistry(
        _materialise(spec) if FILES_KEY in spec.metadata else spec for spec in registry
    )


__all__ = ["pack_registry", "unpack_registry"]
