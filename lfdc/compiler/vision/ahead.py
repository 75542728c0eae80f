"""Object detection a few frames ahead of the tracker, in a second process.

With a fixed table map a frame's objects depend on nothing but its pixels, so they can be
found while the tracker follows the markers of earlier frames. A thread would share the
interpreter lock with the tracker: both run much small Python per frame, and handing the
lock over at every OpenCV call held the two to 1.5 cores of 2. A forked process has its own:
the video reader decodes frames straight into a ring of shared memory, detections come
back through a pipe. Where processes cannot be forked, a thread does the same work.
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
    # Frames in use: DEPTH pending, one with the caller, the reader's decoded ahead, one
    # being decoded (see VideoReader.frames).
    slots = DEPTH + 1 + PREFETCH + 1
    ring = np.ndarray(
        (slots, reader.height, reader.width, 3),
        np.uint8,
        buffer=mmap.mmap(-1, slots * reader.height * reader.width * 3),
    )
    conn, child = mp.get_context("fork").Pipe()
    worker = mp.get_context("fork").Process(
        target=_serve, args=(child, conn, ring, detect), name="lfdc-objects", daemon=True
    )
    # Output buffered now would be written twice, once by the forked copy.
    sys.stdout.flush()
    sys.stderr.flush()
    # A forked copy has only this thread: OpenCV's pool threads must not be there to wait
    # for (a hang), so the copy starts with OpenCV single-threaded.
    with opencv_single_threaded():
        worker.start()
    child.close()
    pending: deque[np.ndarray] = deque()
    try:
        for n, frame in enumerate(reader.frames(into=ring)):
            try:
                conn.send(n)
            except BrokenPipeError:  # the worker has ended: what it sent last says why
                while True:
                    _receive(conn)  # its results, then its error (or that it died)
            pending.append(frame)
            if len(pending) > DEPTH:
                yield pending.popleft(), _receive(conn)
        while pending:
            yield pending.popleft(), _receive(conn)
    finally:
        if worker.is_alive():
            with contextlib.suppress(OSError):  # a worker gone already
                conn.send(None)
        worker.join(timeout=1.0)
        if worker.is_alive():
            worker.terminate()
            worker.join()
        conn.close()


def _receive(conn: Connection) -> list[ObjectDetection]:
    try:
        kind, value = conn.recv()
    except EOFError:
        raise RuntimeError("the object detection process died") from None
    if kind == "error":
        raise RuntimeError(f"object detection failed in its process:\n{value}")
    return value


def _serve(conn: Connection, parent_end: Connection, ring: np.ndarray, detect: Detect) -> None:
    """The worker's loop: frame numbers in, that frame's detections out, until None (or
    the parent's end closes: with the copy of it closed here, a parent that dies ends this)."""
    parent_end.close()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    while True:
        try:
            n = conn.recv()
        except EOFError:
            return
        if n is None:
            return
        try:
            conn.send(("ok", detect(n, ring[n % len(ring)])))
        except Exception:
            conn.send(("error", traceback.format_exc()))
            return
