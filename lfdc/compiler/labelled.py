"""Labelled segments from recorded demos, to train and measure the segment classifier.

This is the one place in the compiler that reads a demo's ground-truth file, and only to
label training data or to score a compile; :func:`lfdc.compiler.compile.compile_video`
never calls it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfdc.compiler.keypoints import find_keypoints
from lfdc.compiler.segments import RobotSegment, majority_label, robot_segments
from lfdc.compiler.signals import compute_signals
from lfdc.compiler.tracks import FrameQuality, ObjectTrack, RobotTrack, Tracks
from lfdc.dsl.header import CompileSettings


@dataclass(frozen=True)
class LabelledDemo:
    source: str
    segments: list[RobotSegment]  # with ground-truth labels


def frame_labels(truth: object, robot: int, frame_count: int) -> list[str | None]:
    """Ground-truth skill of ``robot`` in every frame (None: idle)."""
    labels: list[str | None] = [None] * frame_count
    for interval in truth.skills:  # type: ignore[attr-defined]
        if interval.robot == robot:
            for f in range(max(0, interval.start_frame), min(frame_count, interval.end_frame + 1)):
                labels[f] = interval.skill
    return labels


# Rotational symmetry of each footprint (a cylinder's heading is undefined).
_SYMMETRY_RAD = {"box": np.pi / 2, "triangle": 2 * np.pi / 3, "cylinder": 2 * np.pi}


def perfect_tracks(truth: object) -> Tracks:
    """The tracks a flawless vision stage would output for a recorded demo.

    Run through the same signals and keypoint rules as a compile, they give the reference
    a compile is scored against: what the compiler's own definitions (hysteresis, minimum
    durations) make of the simulator's true poses.
    """
    t = truth  # a DemoGroundTruth; typed loosely so the compiler never imports the runtime
    n = int(t.frame_count)  # type: ignore[attr-defined]
    seen = np.ones(n, dtype=bool)
    robots = [
        RobotTrack(r.id, np.array(r.x), np.array(r.y), np.array(r.theta), seen, seen)
        for r in t.robots  # type: ignore[attr-defined]
    ]
    objects = []
    for k, o in enumerate(t.objects):  # type: ignore[attr-defined]
        visible = np.array(o.visible, dtype=bool)
        theta = np.full(n, np.nan) if o.shape == "cylinder" else np.array(o.theta)
        objects.append(
            ObjectTrack(
                k,
                o.kind,
                o.colour,
                o.shape,
                (o.size_m, o.size_m),
                _SYMMETRY_RAD[o.shape],
                np.where(visible, o.x, np.nan),
                np.where(visible, o.y, np.nan),
                np.where(visible, theta, np.nan),
                visible,
                np.zeros(n, dtype=bool),
                visible,
            )
        )
    for z, zone in enumerate(t.zones):  # type: ignore[attr-defined]
        objects.append(
            ObjectTrack(
                len(t.objects) + z,  # type: ignore[attr-defined]
                "zone",
                zone.colour,
                "box",
                (zone.width_m, zone.height_m),
                np.pi,
                np.full(n, zone.x),
                np.full(n, zone.y),
                np.zeros(n),
                seen,
                np.zeros(n, dtype=bool),
                seen,
            )
        )
    zeros = np.zeros(n, dtype=np.int32)
    quality = FrameQuality(seen, zeros + 4, zeros + len(robots), zeros, zeros, zeros)
    return Tracks(
        source="ground truth",
        fps=float(t.fps),  # type: ignore[attr-defined]
        frame_count=n,
        image_size=(int(t.width_px), int(t.height_px)),  # type: ignore[attr-defined]
        table_size_m=(float(t.table_width_m), float(t.table_height_m)),  # type: ignore[attr-defined]
        homography=np.linalg.inv(np.asarray(t.homography_table_to_pixel)),  # type: ignore[attr-defined]
        robots=tuple(robots),
        objects=tuple(objects),
        quality=quality,
    )


def tracks_for(video: Path, cache: bool = True) -> Tracks:
    """Track a video, reusing ``<video>.tracks.npz`` beside it when that is newer than the
    video and made by this tracker (:data:`~lfdc.compiler.vision.pipeline.TRACKER_REVISION`)."""
    from lfdc.compiler.vision.pipeline import TRACKER_REVISION, track_video

    cached = video.with_name(video.name + ".tracks.npz")
    if cache and cached.exists() and cached.stat().st_mtime >= video.stat().st_mtime:
        tracks = Tracks.load(cached)
        if tracks.meta.get("tracker_revision") == TRACKER_REVISION:
            return tracks
    tracks = track_video(video)
    if cache:
        tracks.save(cached)
    return tracks


def label_demo(video: Path, settings: CompileSettings | None = None) -> LabelledDemo:
    """Cut a recorded demo into pieces and label each by its ground truth's majority skill."""
    from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for

    cfg = settings or CompileSettings()
    truth = DemoGroundTruth.load(truth_path_for(video))
    tracks = tracks_for(video)
    sig = compute_signals(tracks, cfg)
    pieces = robot_segments(sig, find_keypoints(sig), cfg.min_event_frames)
    labels = {rid: frame_labels(truth, rid, sig.frame_count) for rid in sig.robot_ids}
    out = [
        RobotSegment(
            p.robot,
            p.start,
            p.end,
            p.target,
            p.features,
            majority_label(labels[p.robot], p.start, p.end),
        )
        for p in pieces
    ]
    return LabelledDemo(str(video), out)


def training_matrix(demos: list[LabelledDemo]) -> tuple[np.ndarray, list[str], list[str]]:
    """Features, labels and sources of every labelled piece."""
    rows = [s.features for d in demos for s in d.segments]
    labels = [s.label for d in demos for s in d.segments]
    return np.array(rows, dtype=np.float64), labels, [d.source for d in demos]


def label_sequences(demos: list[LabelledDemo]) -> list[list[str]]:
    """Each robot's piece labels in time order, one list per robot per demo."""
    out = []
    for d in demos:
        by_robot: dict[int, list[RobotSegment]] = {}
        for s in d.segments:
            by_robot.setdefault(s.robot, []).append(s)
        out += [[s.label for s in sorted(seq, key=lambda s: s.start)] for seq in by_robot.values()]
    return out
