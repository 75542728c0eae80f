"""The overhead view of a run as an mp4, with what the executor acted on drawn over it
(``lfdc run --record``, the benchmark's replay videos)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lfdc.errors import LfdcError
from lfdc.sim.camera import OverheadCamera
from lfdc.sim.scene import Scene
from lfdc.sim.video import AtomicVideo
from lfdc.sim.world import PHYSICS_DT_S, World


class RunRecorder:
    """Pass ``on_step`` (and ``note`` as the tick callback) to the trial; ``close`` or
    ``abort`` at the end."""

    def __init__(self, scene: Scene, out: Path) -> None:
        if out.suffix.lower() != ".mp4":
            raise LfdcError(f"{out}: the video must be an .mp4 file")
        cam = scene.camera
        self.camera = OverheadCamera(cam, scene.table)
        self.video = AtomicVideo(out, (cam.width_px, cam.height_px), cam.fps)
        self.every = max(1, round(1.0 / (PHYSICS_DT_S * cam.fps)))
        self.steps = 0
        self.sensed: Any = None  # what the executor acted on, drawn over each frame
        self.robot_ids = [r.id for r in scene.robots]

    def note(self, executor: Any) -> None:
        self.sensed = executor.sensor.last_sensed

    def on_step(self, world: World) -> None:
        from lfdc.runtime.camera_sensing import draw_sensed

        if self.steps % self.every == 0:
            frame = self.camera.render(world.state())
            if self.sensed is not None:
                h = self.camera.homography_table_to_pixel
                frame = draw_sensed(frame, self.sensed, self.robot_ids, h)
            self.video.write(frame)
        self.steps += 1

    def close(self) -> Path:
        return self.video.commit()

    def abort(self) -> None:
        self.video.abort()


__all__ = ["RunRecorder"]
