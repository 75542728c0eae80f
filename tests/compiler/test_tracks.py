"""The tracks artefact: typed, saved compactly, reloaded exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lfdc.angles import wrap_angle
from lfdc.compiler.tracks import FrameQuality, ObjectTrack, RobotTrack, Tracks
from lfdc.errors import FileFormatError


def _tracks(n: int = 12) -> Tracks:
    rng = np.random.default_rng(1)
    obs = rng.random(n) > 0.2
    robot = RobotTrack(
        3, rng.random(n), rng.random(n), wrap_angle(rng.normal(0, 3, n)), obs, np.ones(n, bool)
    )
    obj = ObjectTrack(
        0,
        "object",
        "red",
        "box",
        (0.05, 0.05),
        np.pi / 2,
        rng.random(n),
        rng.random(n),
        np.full(n, np.nan),
        obs,
        ~obs,
        np.ones(n, bool),
        ~obs & (np.arange(n) % 2 == 0),
    )
    q = FrameQuality(
        np.ones(n, bool),
        np.full(n, 4),
        np.ones(n, int),
        np.ones(n, int),
        np.zeros(n, int),
        np.zeros(n, int),
        np.arange(n),
    )
    return Tracks(
        "demo.mp4",
        30.0,
        n,
        (640, 480),
        (0.8, 0.6),
        np.eye(3),
        (robot,),
        (obj,),
        q,
        "sim_overhead",
        {"k": 1},
    )


def test_roundtrip(tmp_path: Path) -> None:
    t = _tracks()
    path = t.save(tmp_path / "demo.tracks.npz")
    back = Tracks.load(path)
    assert (back.source, back.fps, back.frame_count, back.image_size, back.meta) == (
        t.source,
        t.fps,
        t.frame_count,
        t.image_size,
        t.meta,
    )
    assert np.array_equal(back.homography, t.homography)
    for a, b in zip((*t.robots, *t.objects), (*back.robots, *back.objects), strict=True):
        for name in ("x", "y", "theta", "observed", "valid"):
            assert np.array_equal(
                getattr(a, name), getattr(b, name), equal_nan=name in ("x", "y", "theta")
            )
    assert back.objects[0].size_m == (0.05, 0.05) and back.robot(3).robot_id == 3
    assert np.array_equal(back.objects[0].occluded, t.objects[0].occluded)
    assert np.array_equal(back.quality.corners_seen, t.quality.corners_seen)
    assert np.array_equal(back.quality.occluder_cells, t.quality.occluder_cells)
    assert not list(tmp_path.glob(".*.tmp")), "atomic write leaves no temp file"


def test_archives_from_before_occluders_still_load(tmp_path: Path) -> None:
    """Version-1 archives without the occluder series read as 'never occluded'."""
    path = _tracks().save(tmp_path / "demo.tracks.npz")
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files if "occlu" not in k}
    np.savez_compressed(path, **arrays)
    back = Tracks.load(path)
    assert not back.objects[0].occluded.any() and not back.quality.occluder_cells.any()


def test_arrays_are_frozen() -> None:
    t = _tracks()
    with pytest.raises(ValueError):
        t.robots[0].x[0] = 1.0


def test_shape_mismatch_rejected() -> None:
    with pytest.raises(ValueError, match="expected shape"):
        RobotTrack(0, np.zeros(3), np.zeros(4), np.zeros(3), np.ones(3, bool), np.ones(3, bool))


def test_damaged_or_foreign_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"nope")
    with pytest.raises(FileFormatError, match=r"bad\.npz"):
        Tracks.load(bad)
    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(FileFormatError, match="damaged tracks archive"):
        Tracks.load(other)
    with pytest.raises(FileFormatError, match="no such tracks file"):
        Tracks.load(tmp_path / "missing.npz")


@pytest.mark.parametrize("shift_first", [False, True])
def test_wrap_angle_range(shift_first: bool) -> None:
    w = wrap_angle(np.array([-np.pi, np.pi, 3 * np.pi, 0.1]), shift_first=shift_first)
    assert np.all(w > -np.pi) and np.all(w <= np.pi)
    angles = np.random.default_rng(0).normal(0.0, 10.0, 1000)
    other = wrap_angle(angles, shift_first=not shift_first)
    np.testing.assert_allclose(wrap_angle(angles, shift_first=shift_first), other, atol=1e-14)
