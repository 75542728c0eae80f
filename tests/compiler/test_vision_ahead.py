"""Object detection ahead of the tracker: every frame once, in order, errors surfaced."""

from __future__ import annotations

import multiprocessing as mp
import os
import time
from pathlib import Path

import numpy as np
import pytest

from lfdc.compiler.vision import ahead
from lfdc.compiler.vision.objects import ObjectDetection
from lfdc.compiler.vision.video import VideoReader
from lfdc.errors import VideoError
from lfdc.sim.scripted import write_video


@pytest.fixture(scope="module")
def video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real mp4v file, each frame a different level: more frames than the ring holds."""
    frames = (np.full((48, 64, 3), 5 * k, np.uint8) for k in range(40))
    return write_video(tmp_path_factory.mktemp("ahead") / "levels.mp4", frames, 30.0)


def _decoded(video: Path) -> list[np.ndarray]:
    with VideoReader(video) as reader:
        return [f.copy() for f in reader.frames(prefetch=False)]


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
def test_every_frame_in_order_with_its_own_pixels(video: Path, where: str) -> None:
    decoded = _decoded(video)
    with VideoReader(video) as reader:
        if where == "process":
            stream = ahead._in_process(reader, _detect)
        else:
            stream = ahead._in_thread(reader.frames(), _detect)
        seen = [(frame.copy(), dets) for frame, dets in stream]
    assert len(seen) == len(decoded) == 40
    for n, ((frame, dets), want) in enumerate(zip(seen, decoded, strict=True)):
        assert np.array_equal(frame, want), f"frame {n} overwritten in the ring"
        assert dets[0].x == n and dets[0].y == float(want.sum())
    pids = {d[0].colour for _, d in seen}
    assert (pids != {str(os.getpid())}) == (where == "process")


def test_the_process_is_the_default_where_it_can_fork(video: Path) -> None:
    if "fork" not in mp.get_all_start_methods():
        pytest.skip("no fork on this platform: the thread is the default")
    with VideoReader(video) as reader:
        out = list(ahead.detected_ahead(reader, _detect))
    assert {d[0].colour for _, d in out} != {str(os.getpid())}


def _fails_on_5(n: int, frame: np.ndarray) -> list[ObjectDetection]:
    if n == 5:
        raise ValueError("bad frame 5")
    return []


def test_a_detector_error_is_raised_in_the_parent(video: Path) -> None:
    with VideoReader(video) as reader, pytest.raises(RuntimeError, match="bad frame 5"):
        list(ahead._in_process(reader, _fails_on_5))


class _PausingReader(VideoReader):
    """Stops for a while after frame 1: a worker that failed on frame 0 is gone by then."""

    def frames(self, *args, **kwargs):
        for n, frame in enumerate(super().frames(*args, **kwargs)):
            yield frame
            if n == 1:
                time.sleep(1.0)


def _fails_on_0(n: int, frame: np.ndarray) -> list[ObjectDetection]:
    if n == 0:
        raise ValueError("bad frame 0")
    return []


def test_a_detector_error_is_raised_even_after_the_worker_is_gone(video: Path) -> None:
    # The frame numbers sent after the worker ended meet a closed pipe: its error is raised,
    # not the pipe's.
    with _PausingReader(video) as reader, pytest.raises(RuntimeError, match="bad frame 0"):
        list(ahead._in_process(reader, _fails_on_0))


def test_stopping_early_ends_the_worker(video: Path) -> None:
    before = set(mp.active_children())
    with VideoReader(video) as reader:
        stream = ahead._in_process(reader, _detect)
        next(stream)
        assert set(mp.active_children()) - before  # the worker runs
        stream.close()
    assert not set(mp.active_children()) - before


def test_a_truncated_video_is_the_readers_own_error_in_the_parent(tmp_path: Path) -> None:
    # The worker decodes: the reader's check (fewer frames than announced) is raised there
    # and must reach the caller as the VideoError it is, naming the file.
    frames = (np.full((48, 64, 3), 4 * k, np.uint8) for k in range(60))
    full = write_video(tmp_path / "full.avi", frames, 30.0, fourcc="MJPG")
    cut = tmp_path / "cut.avi"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    with VideoReader(cut) as reader, pytest.raises(VideoError, match=r"cut\.avi: truncated"):
        list(ahead._in_process(reader, _detect))
