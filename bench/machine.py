"""What every results file records about the machine it was measured on (and, through
:func:`provenance`, the commit and the classifier version): one place, in lfdc.bench_paper."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lfdc.bench_paper.provenance import machine_info, provenance, utc_now
from lfdc.files import atomic_write_text


def write_results(path: Path, results: dict[str, Any], **machine_extra: Any) -> None:
    """``results`` under the provenance header (commit, machine with ``machine_extra``,
    classifier, time), written whole or not at all."""
    header = provenance()
    header["machine"].update(machine_extra)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps({**header, **results}, indent=2) + "\n")


__all__ = ["machine_info", "provenance", "utc_now", "write_results"]
