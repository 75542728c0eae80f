"""Files that must be what their manifest says: sha256 on write, checked again on read.

A checkpoint or a stored policy that was truncated (a full disk, a copy cut short) or
edited is refused with a message naming the file, before torch or SB3 reads a byte of it.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from lfdc.errors import LfdcError
from lfdc.files import atomic_write_text


class IntegrityError(LfdcError):
    """A file does not match the sha256 its manifest recorded (or cannot be read)."""


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def hash_files(folder: Path, names: list[str]) -> dict[str, str]:
    """{relative name: sha256} of ``names`` inside ``folder``."""
    return {name: sha256_of(folder / name) for name in names}


def verify_files(folder: Path, files: dict[str, str], manifest: Path) -> None:
    """Raise :class:`IntegrityError` naming the first file missing or differing."""
    for name, expected in files.items():
        path = folder / name
        if not path.is_file():
            raise IntegrityError(f"{path}: missing (listed in {manifest})")
        actual = sha256_of(path)
        if actual != expected:
            raise IntegrityError(
                f"{path}: sha256 {actual[:12]}... does not match {manifest}'s {expected[:12]}... "
                "(the file was truncated or edited); delete it and learn again"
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


def library_versions() -> dict[str, str]:
    """The versions a saved policy depends on."""
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    import lfdc

    return {
        "lfdc": lfdc.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
        "gymnasium": gymnasium.__version__,
        "numpy": numpy.__version__,
    }


__all__ = [
    "IntegrityError",
    "hash_files",
    "library_versions",
    "read_manifest",
    "sha256_of",
    "verify_files",
    "write_manifest",
]
