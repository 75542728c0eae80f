"""What every results file records: the commit, the machine, the classifier, the time."""

from __future__ import annotations

import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

REPO_ROOT = Path(__file__).resolve().parents[2]


def machine_info(**extra: Any) -> dict[str, Any]:
    """Python, core count and platform, plus ``extra`` (library versions, load)."""
    return {
        "python": platform.python_version(),
        "cpu_count": os.cpu_count(),
        "platform": platform.platform(),
        **extra,
    }


def utc_now() -> str:
    """The time of the measurement, ISO 8601 in UTC."""
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def git_commit(root: Path = REPO_ROOT) -> str:
    """The checked-out commit, with ``+dirty`` when tracked files differ; ``unknown`` outside git."""
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "HEAD"],
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()  # fmt: skip
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, check=True, timeout=10,
        ).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head}+dirty" if dirty else head


def classifier_version() -> str:
    """The stored segment classifier ``lfdc compile`` uses (``segment_skills@N``)."""
    from lfdc.compiler.classifier import store_path
    from lfdc.errors import LfdcError

    try:
        return store_path().name
    except LfdcError as exc:
        return f"none ({exc})"


def provenance() -> dict[str, Any]:
    """The header every ``lfdc bench`` results file starts with."""
    return {
        "commit": git_commit(),
        "machine": machine_info(),
        "classifier": classifier_version(),
        "date_utc": utc_now(),
    }
