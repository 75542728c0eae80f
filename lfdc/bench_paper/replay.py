"""One replay video of a task file on one scene, as ``lfdc run --record`` writes it."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lfdc.skills_lib.registry import SkillRegistry


def record_replay(
    task_file: Path,
    scene_seed: int,
    robots: int | None,
    out: Path,
    registry: SkillRegistry | None = None,
) -> Path:
    """Run ``task_file`` on scene ``scene_seed`` (with ``registry``'s skills) and write the
    overhead view to ``out`` (.mp4)."""
    from lfdc.dsl.taskfile import load_task
    from lfdc.runtime.recording import RunRecorder
    from lfdc.runtime.trial import run_trial, task_family

    task = load_task(task_file).task
    scene = task_family(task).generate_scene(scene_seed, robots)
    recorder = RunRecorder(scene, out)
    try:
        run_trial(task, scene, on_step=recorder.on_step, registry=registry)
    except BaseException:
        recorder.abort()
        raise
    return recorder.close()
