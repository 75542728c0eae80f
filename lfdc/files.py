"""Writing files so that a crash never leaves half of one: a temporary file, then a rename.

Missing parent folders are created. A place that cannot be written (a folder where the
file should be, a file where a folder should be, no permission) is one
:class:`~lfdc.errors.OutputError` naming the path, and nothing is left behind.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from lfdc.errors import OutputError

FILE_MODE = 0o644


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write through a temporary file in the same folder, then rename: never half a file."""
    _atomic_write(path, "w", lambda fh: fh.write(text))


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Binary twin of :func:`atomic_write_text`."""
    _atomic_write(path, "wb", lambda fh: fh.write(data))


def tree_sha256(root: str | os.PathLike[str], skip_dirs: tuple[str, ...] = ()) -> str:
    """One sha256 over every file's relative path and bytes under ``root`` (folders named
    in ``skip_dirs`` aside): whether two trees hold the same files."""
    base = Path(root)
    skip = set(skip_dirs)
    digest = hashlib.sha256()
    for path in sorted(p for p in base.rglob("*") if p.is_file()):
        rel = path.relative_to(base)
        if not skip.intersection(rel.parts):
            digest.update(str(rel).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def cannot_write(path: str | os.PathLike[str], exc: OSError) -> OutputError:
    """The one-line error for an output that could not be written."""
    return OutputError(f"{path}: cannot write: {exc.strerror or exc}")


def _atomic_write(
    path: str | os.PathLike[str], mode: str, write: Callable[[IO[Any]], object]
) -> None:
    target = Path(path)
    tmp: str | None = None
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
        os.chmod(tmp, FILE_MODE)  # mkstemp makes 0600; a task file is meant to be shared
        encoding = None if "b" in mode else "utf-8"
        with os.fdopen(fd, mode, encoding=encoding) as fh:
            write(fh)
        os.replace(tmp, target)
    except OSError as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise cannot_write(path, exc) from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise
