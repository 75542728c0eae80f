"""Reading video frames with OpenCV, with errors that name the file."""

from __future__ import annotations

import contextlib
import queue
import threading
from collections.abc import Generator, Iterator
from pathlib import Path

import cv2
import numpy as np

from lfdc.errors import VideoError


class VideoReader:
    """Frames of one video file, decoded by OpenCV's FFmpeg backend (H.264, MPEG-4, MJPG...).

    Raises :class:`VideoError` when the file is missing, cannot be opened, holds no frames,
    or stops decoding well before the frame count its container announces (truncated).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise VideoError(f"{self.path}: no such video file")
        if self.path.stat().st_size == 0:
            raise VideoError(f"{self.path}: empty video file (0 bytes)")
        # One decoder thread: frames are decoded ahead in a thread of their own while the
        # other core tracks; FFmpeg's own threads would only add switching (a third more
        # CPU per frame on two cores).
        cap = cv2.VideoCapture(str(self.path), cv2.CAP_FFMPEG, [cv2.CAP_PROP_N_THREADS, 1])
        if not cap.isOpened():
            cap.release()
            raise VideoError(
                f"{self.path}: cannot open video (unreadable, truncated or unknown format)"
            )
        self._cap = cap
        fps = float(cap.get(cv2.CAP_PROP_FPS) or 0.0)
        self.fps = fps if np.isfinite(fps) and 0.5 < fps < 1000 else 30.0
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT) or 0)
        self.announced_frames = max(n, 0)
        self.width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        self.height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))

    def frames(self, limit: int | None = None, prefetch: bool = True) -> Iterator[np.ndarray]:
        """Yield BGR frames in order; raise :class:`VideoError` if none decode or decoding stops short.

        With ``prefetch`` a background thread decodes ahead (OpenCV releases the GIL while
        decoding), so decoding overlaps the tracking of the previous frames.
        """
        count = 0
        source = self._prefetched() if prefetch else self._direct()
        try:
            for frame in source:
                if limit is not None and count >= limit:
                    break
                count += 1
                yield frame
        finally:
            source.close()
        if count == 0:
            raise VideoError(f"{self.path}: no decodable frames (empty or corrupt video)")
        # MP4/MOV/AVI index every frame, so a shortfall is a truncated file (one frame of
        # slack: real recorders often index a last, empty frame); other containers (MKV,
        # WebM) only estimate the count from their duration.
        exact = self.path.suffix.lower() in {".mp4", ".m4v", ".mov", ".avi"}
        short = (
            count < self.announced_frames - 1 if exact else count < 0.95 * self.announced_frames - 2
        )
        if limit is None and self.announced_frames and short:
            raise VideoError(
                f"{self.path}: truncated video: decoded {count} of {self.announced_frames} frames"
            )

    def _direct(self) -> Generator[np.ndarray, None, None]:
        while True:
            ok, frame = self._cap.read()
            if not ok or frame is None:
                return
            yield frame

    def _prefetched(self, depth: int = 6) -> Generator[np.ndarray, None, None]:
        q: queue.Queue[np.ndarray | None] = queue.Queue(maxsize=depth)
        stop = threading.Event()

        def work() -> None:
            try:
                while not stop.is_set():
                    ok, frame = self._cap.read()
                    item = frame if ok and frame is not None else None
                    while not stop.is_set():
                        try:
                            q.put(item, timeout=0.05)
                            break
                        except queue.Full:
                            continue
                    if item is None:
                        return
            except Exception:  # a decoder crash ends the stream; the count check reports it
                q.put(None)

        thread = threading.Thread(target=work, name="lfdc-video-prefetch", daemon=True)
        thread.start()
        try:
            while True:
                item = q.get()
                if item is None:
                    return
                yield item
        finally:
            stop.set()
            # A reader that stops early (the first pass) must not wait out a blocked put.
            while thread.is_alive():
                with contextlib.suppress(queue.Empty):
                    q.get(timeout=0.005)
            thread.join()

    def close(self) -> None:
        """Release the decoder."""
        self._cap.release()

    def __enter__(self) -> VideoReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
