"""Writing an overhead video safely: an mp4v file in a temporary name beside the target,
renamed into place only when complete, so a failed or interrupted run leaves nothing."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from lfdc.errors import VideoError
from lfdc.files import cannot_write

# mkstemp makes 0600 files; a video is for anyone to watch.
VIDEO_MODE = 0o644


class AtomicVideo:
    """``write`` frames, then ``commit`` (rename into place) or ``abort`` (remove)."""

    def __init__(self, out: Path, size: tuple[int, int], fps: float) -> None:
        import cv2

        self.out = out
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp.mp4", dir=out.parent)
        except OSError as exc:
            raise cannot_write(out, exc) from None
        os.close(fd)
        self.tmp = Path(tmp)
        self.writer = cv2.VideoWriter(tmp, cv2.VideoWriter.fourcc(*"mp4v"), fps, size)
        if not self.writer.isOpened():
            self.tmp.unlink(missing_ok=True)
            raise VideoError(f"{out}: cannot open an mp4v video writer")
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        self.writer.write(frame)
        self.frames += 1

    def commit(self) -> Path:
        self.writer.release()
        try:
            os.chmod(self.tmp, VIDEO_MODE)
            os.replace(self.tmp, self.out)
        except OSError as exc:
            self.tmp.unlink(missing_ok=True)
            raise cannot_write(self.out, exc) from None
        return self.out

    def abort(self) -> None:
        self.writer.release()
        self.tmp.unlink(missing_ok=True)


__all__ = ["VIDEO_MODE", "AtomicVideo"]
