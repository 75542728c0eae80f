"""Decoding real video files, H.264 included, and clear errors for bad input."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from lfdc.compiler.vision import default_profile, track_video
from lfdc.compiler.vision.video import VideoReader
from lfdc.errors import LfdcError, VideoError, VisionError
from lfdc.sim.scripted import demo_scene, write_video

av = pytest.importorskip("av")


def _h264(path: Path, frames: list[np.ndarray], fps: int = 30) -> Path:
    """Encode with PyAV's libx264 (OpenCV's wheel has no H.264 writer), as a phone would."""
    with av.open(str(path), "w") as out:
        stream = out.add_stream("libx264", rate=fps)
        stream.width, stream.height = frames[0].shape[1], frames[0].shape[0]
        stream.pix_fmt = "yuv420p"
        stream.options = {"crf": "18", "preset": "veryfast"}
        for f in frames:
            for packet in stream.encode(av.VideoFrame.from_ndarray(f, format="bgr24")):
                out.mux(packet)
        for packet in stream.encode():
            out.mux(packet)
    return path


def test_h264_video_is_decoded_and_tracked(tmp_path: Path) -> None:
    scene = demo_scene(n_frames=30, n_robots=2)
    path = _h264(tmp_path / "phone.mp4", list(scene.frames()))
    assert av.open(str(path)).streams.video[0].codec_context.name == "h264"
    tracks = track_video(path)
    assert tracks.frame_count == 30
    truth = scene.robots[0]
    r = tracks.robot(0)
    assert np.sqrt(np.mean((r.x - truth[:, 0]) ** 2 + (r.y - truth[:, 1]) ** 2)) < 0.005


def _blank(n: int) -> list[np.ndarray]:
    return [np.full((480, 640, 3), 128, np.uint8) for _ in range(n)]


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(VideoError, match="no such video file"):
        track_video(tmp_path / "nope.mp4")


def test_empty_file(tmp_path: Path) -> None:
    p = tmp_path / "empty.mp4"
    p.write_bytes(b"")
    with pytest.raises(VideoError, match=r"empty\.mp4: empty video file"):
        track_video(p)


def test_garbage_file(tmp_path: Path) -> None:
    p = tmp_path / "junk.mp4"
    p.write_bytes(b"this is not a video" * 100)
    with pytest.raises(VideoError, match=r"junk\.mp4"):
        track_video(p)


@pytest.mark.parametrize("keep", [0.5, 0.9])
def test_truncated_file(tmp_path: Path, keep: float) -> None:
    scene = demo_scene(n_frames=40, n_robots=1)
    full = scene.write(tmp_path / "full.avi", "MJPG")
    data = full.read_bytes()
    cut = tmp_path / "cut.avi"
    cut.write_bytes(data[: int(len(data) * keep)])
    with pytest.raises(VideoError, match=r"cut\.avi"), VideoReader(cut) as r:
        list(r.frames())


def test_video_with_no_frames(tmp_path: Path) -> None:
    p = tmp_path / "noframes.avi"
    w = cv2.VideoWriter(str(p), cv2.VideoWriter_fourcc(*"MJPG"), 30, (640, 480))
    w.release()
    with pytest.raises(VideoError, match=r"noframes\.avi"):
        track_video(p)


def test_video_without_markers(tmp_path: Path) -> None:
    p = write_video(tmp_path / "plain.mp4", iter(_blank(10)), 30)
    with pytest.raises(VisionError, match=r"plain\.mp4: no ArUco markers"):
        track_video(p)


def test_table_corners_never_seen(tmp_path: Path) -> None:
    frames = list(demo_scene(n_frames=10, n_robots=2).frames())
    for f in frames:
        f[380:, :120] = 128  # the lower-left corner marker is always covered
    p = write_video(tmp_path / "nocorner.mp4", iter(frames), 30)
    with pytest.raises(
        VisionError, match=r"nocorner\.mp4: table corner markers .* never all seen"
    ) as exc:
        track_video(p)
    assert "\n" not in str(exc.value)


def test_errors_share_the_root(tmp_path: Path) -> None:
    with pytest.raises(LfdcError):
        track_video(tmp_path / "nope.mp4")


def test_calibrated_video_without_robots(tmp_path: Path) -> None:
    cal = tmp_path / "cal.json"
    cal.write_text('{"homography": [[0.0014, 0, -0.05], [0, -0.0014, 0.64], [0, 0, 1]]}')
    profile = default_profile()
    profile.homography.calibration_file = str(cal)
    p = write_video(tmp_path / "empty_table.mp4", iter(_blank(10)), 30)
    with pytest.raises(VisionError, match=r"empty_table\.mp4: no robot markers"):
        track_video(p, profile)
