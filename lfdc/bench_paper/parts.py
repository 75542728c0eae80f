"""The finished parts of a paper run, kept in its folder so that an interrupted run resumes.

A full ``lfdc bench paper`` is hours of learning (seven rows, 30 minutes a training, three
baseline seeds). Each part (a row's method evaluation, one learned skill with its trials,
one baseline training seed) is written to ``OUT/parts/<name>.json`` the moment it ends,
with the settings that made it and the commit it ran at. ``--resume`` takes a part from
there when its settings are the run's own, so a run stopped after the fifth hour loses at
most the part it was in; anything else is run again and overwritten.
"""

from __future__ import annotations

import json
import os
import re
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfdc.bench_paper.provenance import utc_now
from lfdc.files import atomic_write_text

PARTS_DIR = "parts"
PART_FORMAT = "lfdc-bench-paper-part/1"
CANNOT_RUN = "cannot run yet"
_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class PartStore:
    """``OUT/parts``: one JSON file per finished part, tagged with the run's settings."""

    folder: Path
    settings: dict[str, Any]  # what a part's result depends on: trials, seeds, budgets
    made: dict[str, Any]  # the commit and machine a new part is made at
    resume: bool = False
    used: dict[str, dict[str, Any]] = field(default_factory=dict)  # part -> where it was made

    def path(self, name: str) -> Path:
        return self.folder / f"{_UNSAFE.sub('_', name)}.json"

    def get(self, name: str) -> dict[str, Any] | None:
        """The part's result when ``--resume`` is on and it was made with these settings."""
        if not self.resume:
            return None
        try:
            doc = json.loads(self.path(name).read_text())
        except (OSError, ValueError):
            return None
        if doc.get("format") != PART_FORMAT or doc.get("settings") != self.settings:
            return None
        self.used[name] = {**doc["made"], "resumed": True}
        return {**doc["result"], "resumed_from": {"part": name, **doc["made"]}}

    def take(self, name: str, log: Callable[[str], None]) -> dict[str, Any] | None:
        """:meth:`get`, saying so in ``log`` when the part is resumed."""
        kept = self.get(name)
        if kept is not None:
            log(f"{name}: resumed (made at {kept['resumed_from'].get('commit', '?')})")
        return kept

    def put(self, name: str, result: dict[str, Any]) -> dict[str, Any]:
        """Keep ``result`` as part ``name`` (written whole or not at all) and return it."""
        made = {
            **self.made,
            "finished_utc": utc_now(),
            "load_average": [round(x, 2) for x in os.getloadavg()],  # the machine is shared
        }
        doc = {
            "format": PART_FORMAT,
            "part": name,
            "settings": self.settings,
            "made": made,
            "result": result,
        }
        self.folder.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.path(name), json.dumps(doc, indent=1) + "\n")
        self.used[name] = {**made, "resumed": False}
        return result

    def summary(self) -> dict[str, Any]:
        """Which commit made how many of the parts this run used, and each part's origin."""
        commits = Counter(made.get("commit", "unknown") for made in self.used.values())
        resumed = sum(made["resumed"] for made in self.used.values())
        return {
            "count": len(self.used),
            "resumed": resumed,
            "commits": dict(commits),
            "parts": self.used,
        }

    def run(
        self, name: str, compute: Callable[[], dict[str, Any]], log: Callable[[str], None]
    ) -> dict[str, Any]:
        """Part ``name``: resumed when kept, else computed and kept (a part that cannot run
        is not kept: it costs nothing to try again)."""
        kept = self.take(name, log)
        if kept is not None:
            return kept
        result = compute()
        return result if result.get("status") == CANNOT_RUN else self.put(name, result)


__all__ = ["CANNOT_RUN", "PARTS_DIR", "PartStore"]
