"""The method's learning step for contact rows, through ``lfdc learn`` once it exists.

The command is run as a user would run it (a subprocess, into a skill store in the run's
folder), so the harness depends on its command line only; a failure becomes the row's
"cannot run yet" reason rather than a crash of the whole run.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lfdc.skills_lib.registry import SkillRegistry

# --quick: seconds of learning per skill (the full run gives the method 30 minutes).
QUICK_LEARN_S = 20.0
FULL_LEARN_S = 30 * 60.0
# Extra demonstrations recorded for the learner, as in the paper (50 for a contact task).
QUICK_DEMOS = 3
FULL_DEMOS = 50


def learn(task_file: Path, skills_dir: Path, quick: bool, seed: int) -> str | None:
    """Record the extra demos, then learn the task's ``learn:`` skills into ``skills_dir``;
    None on success, else why not."""
    from lfdc.dsl.taskfile import load_task

    budget_s = QUICK_LEARN_S if quick else FULL_LEARN_S
    family = load_task(task_file).task.family or ""
    demos = skills_dir.parent / f"demos_{family}"
    record = [sys.executable, "-m", "lfdc", "demo", "record", family, "-o", str(demos)]
    record += ["--count", str(QUICK_DEMOS if quick else FULL_DEMOS), "--seed", str(seed)]
    proc = subprocess.run(record, capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        return f"recording the extra demos failed (exit {proc.returncode}): {last}"
    cmd = [sys.executable, "-m", "lfdc", "learn", str(task_file), "--skills", str(skills_dir)]
    cmd += ["--demos", str(demos), "--seed", str(seed), "--budget", f"{budget_s:g}s"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=budget_s * 4 + 600)
    if proc.returncode != 0:
        last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
        return f"`{' '.join(cmd[2:])}` failed (exit {proc.returncode}): {last}"
    return None


def registry_for(skills_dir: Path) -> SkillRegistry:
    """The apriori skills plus those learned into ``skills_dir``."""
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    return registry_with_store(SkillStore(skills_dir))
