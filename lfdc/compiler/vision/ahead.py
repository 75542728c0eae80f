"""Object detection a few frames ahead of the tracker, in a second process.

With a fixed table map a frame's objects depend on nothing but its pixels, so they can be
found while the tracker follows the markers of earlier frames. A thread would share the
interpreter lock with the tracker: both run much small Python per frame, and handing the
lock over at every OpenCV call held the two to 1.5 cores of 2. A forked process has its own,
and it decodes too: it reads each frame straight into a ring of shared memory, finds its
objects and sends them through a pipe, so the tracker's process runs one thread, never
waiting for the lock on a decoder thread of its own. Where processes cannot be forked, a
thread finds the objects of frames the caller decodes.
"""

from __future__ import annotations

import contextlib
import mmap
import multiprocessing as mp
import signal
import sys
import traceback
from collections import deque
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from multiprocessing.connection import Connection

import cv2
import numpy as np

from lfdc.compiler.vision.objects import ObjectDetection
from lfdc.compiler.vision.video import PREFETCH, VideoReader
from lfdc.errors import VideoError

Detect = Callable[[int, np.ndarray], list[ObjectDetection]]
DEPTH = 8  # frames in flight: enough to ride out a slow frame (a whole-frame search) on either side


@contextlib.contextmanager
def opencv_single_threaded() -> Iterator[None]:
    """OpenCV's own worker threads off for the block, and back as they were after it."""
    before = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        yield
    finally:
        cv2.setNumThreads(before)


def detected_ahead(reader: VideoReader, detect: Detect) -> Iterator[tuple[np.ndarray, list]]:
    """Each frame of ``reader`` with ``detect(n, frame)``, computed up to ``DEPTH`` frames ahead."""
    if "fork" in mp.get_all_start_methods():
        return _in_process(reader, detect)
    return _in_thread(reader.frames(), detect)


def _in_thread(frames: Iterator[np.ndarray], detect: Detect) -> Iterator[tuple[np.ndarray, list]]:
    pending: deque[tuple[np.ndarray, Future[list[ObjectDetection]]]] = deque()
    with ThreadPoolExecutor(1, thread_name_prefix="objects") as pool:
        try:
            for n, frame in enumerate(frames):
                pending.append((frame, pool.submit(detect, n, frame)))
                if len(pending) > DEPTH:
                    frame, job = pending.popleft()
                    yield frame, job.result()
            while pending:
                frame, job = pending.popleft()
                yield frame, job.result()
        finally:
            for _, job in pending:
                job.cancel()


def _in_process(reader: VideoReader, detect: Detect) -> Iterator[tuple[np.ndarray, list]]:
    # Frames in use: DEPTH detected ahead, one with the caller, the reader's decoded ahead,
    # one being decoded (see VideoReader.frames).
    slots = DEPTH + 1 + PREFETCH + 1
    ring = np.ndarray(
        (slots, reader.height, reader.width, 3),
        np.uint8,
        buffer=mmap.mmap(-1, slots * reader.height * reader.width * 3),
    )
    conn, child = mp.get_context("fork").Pipe()
    worker = mp.get_context("fork").Process(
        target=_serve, args=(child, conn, reader, ring, detect), name="lfdc-objects", daemon=True
    )
    # Output buffered now would be written twice, once by the forked copy.
    sys.stdout.flush()
    sys.stderr.flush()
    # A forked copy has only this thread: OpenCV's pool threads must not be there to wait
    # for (a hang), so the copy starts with OpenCV single-threaded.
    with opencv_single_threaded():
        worker.start()
    child.close()
    try:
        n = 0
        while (dets := _receive(conn)) is not None:
            yield ring[n % slots], dets
            # The caller is done with frame n: its slot may be decoded into. A worker past
            # its last frame has stopped reading (what it sent last is read next).
            with contextlib.suppress(BrokenPipeError, ConnectionResetError):
                conn.send(n)
            n += 1
    finally:
        if worker.is_alive():
            with contextlib.suppress(OSError):  # a worker gone already
                conn.send(None)
        worker.join(timeout=1.0)
        if worker.is_alive():
            worker.terminate()
            worker.join()
        conn.close()


def _receive(conn: Connection) -> list[ObjectDetection] | None:
    """The next frame's detections (it is in the ring), or None after the last frame."""
    try:
        kind, value = conn.recv()
    except EOFError:
        raise RuntimeError("the object detection process died") from None
    if kind == "video":  # the reader's own error (a truncated file, say), as it was raised
        raise VideoError(value)
    if kind == "error":
        raise RuntimeError(f"object detection failed in its process:\n{value}")
    return value if kind == "ok" else None


def _serve(
    conn: Connection, parent_end: Connection, reader: VideoReader, ring: np.ndarray, detect: Detect
) -> None:
    """The worker: decode each frame into the ring, find its objects, send them; a frame is
    taken only once the parent is done with the one whose slot it will be decoded into.
    Ends after the last frame, on None, or when the parent's end closes (with the copy of it
    closed here, a parent that dies ends this)."""
    parent_end.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    # Taking frame k lets the reader decode up to k + PREFETCH + 1 (see VideoReader.frames):
    # into the slot of frame k - DEPTH - 1, which the parent must be done with.
    done = -1
    try:
        for k, frame in enumerate(reader.frames(into=ring)):
            conn.send(("ok", detect(k, frame)))
            while done < k - DEPTH:
                got = conn.recv()
                if got is None:
                    return
                done = got
        conn.send(("end", None))
    except (EOFError, BrokenPipeError):
        return
    except VideoError as exc:
        conn.send(("video", str(exc)))
    except Exception:
        conn.send(("error", traceback.format_exc()))
