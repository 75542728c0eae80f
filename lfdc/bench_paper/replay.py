"""One replay video of a task file on one scene, as ``lfdc run --record`` writes it."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from lfdc.errors import VideoError
from lfdc.files import cannot_write

# Physics runs at 60 Hz; the camera's frame rate decides which steps are drawn.
PHYSICS_HZ = 60.0
# mkstemp makes 0600 files; a video is for anyone to watch.
VIDEO_MODE = 0o644


def record_replay(task_file: Path, scene_seed: int, robots: int | None, out: Path) -> Path:
    """Run ``task_file`` on scene ``scene_seed`` and write the overhead view to ``out`` (.mp4)."""
    import cv2

    from lfdc.dsl.taskfile import load_task
    from lfdc.runtime.trial import run_trial, task_family
    from lfdc.sim.camera import OverheadCamera

    task = load_task(task_file).task
    scene = task_family(task).generate_scene(scene_seed, robots)
    camera = OverheadCamera(scene.camera, scene.table)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp.mp4", dir=out.parent)
    except OSError as exc:
        raise cannot_write(out, exc) from None
    os.close(fd)
    size = (scene.camera.width_px, scene.camera.height_px)
    writer = cv2.VideoWriter(tmp, cv2.VideoWriter_fourcc(*"mp4v"), scene.camera.fps, size)  # type: ignore[attr-defined]
    if not writer.isOpened():
        Path(tmp).unlink(missing_ok=True)
        raise VideoError(f"{out}: cannot open an mp4v video writer")
    every = max(1, round(PHYSICS_HZ / scene.camera.fps))
    steps = [0]

    def on_step(world: object) -> None:
        if steps[0] % every == 0:
            writer.write(camera.render(world.state()))  # type: ignore[attr-defined]
        steps[0] += 1

    try:
        run_trial(task, scene, on_step=on_step)
    finally:
        writer.release()
    try:
        os.chmod(tmp, VIDEO_MODE)
        os.replace(tmp, out)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise cannot_write(out, exc) from None
    return out
