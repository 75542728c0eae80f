"""What every results file records about the machine it was measured on."""

from __future__ import annotations

import os
import platform
import time
from typing import Any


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
