"""A training checkpoint's files must be what its manifest says: sha256 on write, checked
again on read, before torch or SB3 unpickles a byte of them.

Hashing and comparing are the skill store's (:mod:`lfdc.skills_lib.manifest`); a checkpoint
has its own small JSON manifest, so a truncated (a full disk, a copy cut short) or edited
checkpoint is refused with a message naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lfdc.errors import LfdcError
from lfdc.files import atomic_write_text
from lfdc.skills_lib.manifest import file_problems, sha256_file


class IntegrityError(LfdcError):
    """A file does not match the sha256 its manifest recorded (or cannot be read)."""


def hash_files(folder: Path, names: list[str]) -> dict[str, str]:
    """{relative name: sha256} of ``names`` inside ``folder``."""
    return {name: sha256_file(folder / name) for name in names}


def verify_files(folder: Path, files: dict[str, str], manifest: Path) -> None:
    """Raise :class:`IntegrityError` naming the first file missing or differing."""
    problems = [p for p in file_problems(folder, files) if "extra file" not in p]
    if problems:
        raise IntegrityError(
            f"{problems[0]} (checked against {manifest.name}): the file was truncated or "
            "edited; delete the run folder to learn afresh"
        )


def read_manifest(path: Path) -> dict[str, Any]:
    """A JSON manifest, or an :class:`IntegrityError` naming it."""
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise IntegrityError(f"{path}: missing") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise IntegrityError(f"{path}: not a readable JSON manifest ({exc})") from None
    if not isinstance(data, dict) or not isinstance(data.get("files"), dict):
        raise IntegrityError(f"{path}: not an lfdc manifest (no 'files' table)")
    return data


def write_manifest(path: Path, data: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


__all__ = ["IntegrityError", "hash_files", "read_manifest", "verify_files", "write_manifest"]
