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

PREFETCH = 6  # frames decoded ahead by the reader's thread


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

    def frames(
        self, limit: int | None = None, prefetch: bool = True, into: np.ndarray | None = None
    ) -> Iterator[np.ndarray]:
        """Yield BGR frames in order; raise :class:`VideoError` if none decode or decoding stops short.

        With ``prefetch`` a background thread decodes up to ``PREFETCH`` frames ahead (OpenCV
        releases the GIL while decoding), so decoding overlaps the tracking of the previous
        frames. With ``into``, a ``(slots, height, width, 3)`` ring, frame ``k`` is decoded
        straight into ``into[k % slots]`` (no copy on the way to a second process): the
        caller must be done with frame ``k`` before it takes frame
        ``k + slots - PREFETCH - 1``.
        """
        count = 0
        source = self._prefetched(into) if prefetch else self._direct(into)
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

    def _read(self, into: np.ndarray | None, k: int) -> np.ndarray | None:
        if into is None:
            ok, frame = self._cap.read()
            return frame if ok else None
        slot = into[k % len(into)]
        ok, frame = self._cap.read(slot)
        if not ok or frame is None:
            return None
        if not np.shares_memory(frame, slot):  # reallocated: the frame's size changed
            if frame.shape != slot.shape:
                raise VideoError(
                    f"{self.path}: frame {k} is {frame.shape[1]}x{frame.shape[0]}, "
                    f"not the {slot.shape[1]}x{slot.shape[0]} the video announces"
                )
            slot[...] = frame
        return slot

    def _direct(self, into: np.ndarray | None) -> Generator[np.ndarray, None, None]:
        k = 0
        while (frame := self._read(into, k)) is not None:
            yield frame
            k += 1

    def _prefetched(self, into: np.ndarray | None) -> Generator[np.ndarray, None, None]:
        q: queue.Queue[np.ndarray | BaseException | None] = queue.Queue(maxsize=PREFETCH)
        stop = threading.Event()

        def work() -> None:
            k = 0
            try:
                while not stop.is_set():
                    item = self._read(into, k)
                    k += 1
                    while not stop.is_set():
                        try:
                            q.put(item, timeout=0.05)
                            break
                        except queue.Full:
                            continue
                    if item is None:
                        return
            except VideoError as e:  # raised where the frames are taken
                q.put(e)
            except Exception:  # a decoder crash ends the stream; the count check reports it
                q.put(None)

        thread = threading.Thread(target=work, name="lfdc-video-prefetch", daemon=True)
        thread.start()
        try:
            while True:
                item = q.get()
                if item is None:
                    return
                if isinstance(item, BaseException):
                    raise item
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
