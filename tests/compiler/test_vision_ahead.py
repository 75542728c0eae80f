"""Object detection ahead of the tracker: every frame once, in order, errors surfaced."""

from __future__ import annotations

import multiprocessing as mp
import os

import numpy as np
import pytest

from lfdc.compiler.vision import ahead
from lfdc.compiler.vision.objects import ObjectDetection


def _frames(count: int) -> list[np.ndarray]:
    rng = np.random.default_rng(0)
    return [rng.integers(0, 255, (48, 64, 3), dtype=np.uint8) for _ in range(count)]


def _detect(n: int, frame: np.ndarray) -> list[ObjectDetection]:
    """A stand-in detector that reports what it saw: the frame number, the pixel sum and
    the process it ran in."""
    return [
        ObjectDetection(
            colour=str(os.getpid()),
            shape="box",
            kind="object",
            x=float(n),
            y=float(frame.sum()),
            theta=0.0,
            symmetry_rad=0.0,
            size_m=(0.0, 0.0),
            area_m2=0.0,
            fill=1.0,
            centre_px=(0.0, 0.0),
        )
    ]


@pytest.mark.parametrize("where", ["process", "thread"])
def test_every_frame_in_order_with_its_own_pixels(where: str) -> None:
    frames = _frames(23)  # more than the ring holds, so slots are reused
    stream = ahead._in_process if where == "process" else ahead._in_thread
    out = list(stream(iter(frames), _detect))
    assert len(out) == len(frames)
    for n, ((frame, dets), sent) in enumerate(zip(out, frames, strict=True)):
        assert frame is sent
        assert dets[0].x == n and dets[0].y == float(sent.sum())
    pids = {d[0].colour for _, d in out}
    assert (pids != {str(os.getpid())}) == (where == "process")


def test_the_process_is_the_default_where_it_can_fork() -> None:
    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork on this platform: the thread is the default")
    out = list(ahead.detected_ahead(iter(_frames(3)), _detect))
    assert {d[0].colour for _, d in out} != {str(os.getpid())}


def _fails_on_5(n: int, frame: np.ndarray) -> list[ObjectDetection]:
    if n == 5:
        raise ValueError("bad frame 5")
    return []


def test_a_detector_error_is_raised_in_the_parent() -> None:
    with pytest.raises(RuntimeError, match="bad frame 5"):
        list(ahead._in_process(iter(_frames(12)), _fails_on_5))


def test_stopping_early_ends_the_worker() -> None:
    before = set(mp.active_children())
    stream = ahead._in_process(iter(_frames(40)), _detect)
    next(stream)
    assert set(mp.active_children()) - before  # the worker runs
    stream.close()
    assert not set(mp.active_children()) - before
