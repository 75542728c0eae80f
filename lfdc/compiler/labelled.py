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
from lfdc.compiler.tracks import Tracks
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


def tracks_for(video: Path, cache: bool = True) -> Tracks:
    """Track a video, reusing ``<video>.tracks.npz`` beside it when present."""
    from lfdc.compiler.vision.pipeline import track_video

    cached = video.with_name(video.name + ".tracks.npz")
    if cache and cached.exists() and cached.stat().st_mtime >= video.stat().st_mtime:
        return Tracks.load(cached)
    tracks = track_video(video)
    if cache:
        tracks.save(cached)
    return tracks


def label_demo(video: Path, settings: CompileSettings | None = None) -> LabelledDemo:
    """Cut a recorded demo into pieces and label each by its ground truth's majority skill."""
    from lfdc.runtime.groundtruth import DemoGroundTruth, truth_path_for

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
