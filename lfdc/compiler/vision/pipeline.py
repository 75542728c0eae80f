"""``track_video``: one video in, typed :class:`~lfdc.compiler.tracks.Tracks` out.

Two passes over the file. The first reads only until the table's corner markers have been
seen in ``warmup_frames`` frames (usually the first half second) and fixes the pixel ->
table map; the second tracks every frame. Markers are searched in the whole frame every
``full_search_every`` frames and whenever a robot goes missing, and otherwise only in small
windows around each robot's predicted position (the cost of ArUco detection grows with the
area searched). Objects are found on a half-resolution HSV image by a second process, a
few frames ahead of the marker search (with a fixed map they depend on nothing else, see
:mod:`~lfdc.compiler.vision.ahead`); a thread decodes ahead. Each frame is also judged for
occluders (a hand), which explain objects and robots that vanish under them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

import lfdc
from lfdc.compiler.tracks import FrameQuality, Tracks
from lfdc.compiler.vision.ahead import detected_ahead, opencv_single_threaded
from lfdc.compiler.vision.aruco import MarkerDetections, MarkerDetector, SearchWindow
from lfdc.compiler.vision.homography import (
    CornerFitter,
    apply_homography,
    load_calibration,
    median_homography,
    normalise,
)
from lfdc.compiler.vision.objects import ColourShapeDetector, Detector, ObjectDetection
from lfdc.compiler.vision.occluders import OccluderMap
from lfdc.compiler.vision.profile import CameraProfile, default_profile
from lfdc.compiler.vision.tracker import ObjectTracker, RobotTracker
from lfdc.compiler.vision.video import VideoReader
from lfdc.compiler.vision.zones import ZoneAccumulator
from lfdc.errors import VisionError

Progress = Callable[[int, int], None]

# Bumped whenever a change here or below changes the tracks a video gives: saved tracks of
# another revision are stale (``tracks_for`` tracks their video again).
TRACKER_REVISION = 3


def fit_table_homography(video_path: str | Path, profile: CameraProfile) -> tuple[np.ndarray, dict]:
    """The pixel -> table map of a video (first pass); raises VisionError if corners never show."""
    if profile.homography.calibration_file:
        return load_calibration(profile.resolve(profile.homography.calibration_file)), {
            "source": "calibration_file"
        }
    markers = MarkerDetector(profile)
    fitter = CornerFitter(profile)
    fits: list[np.ndarray] = []
    errors: list[float] = []
    frames = any_marker = best_corners = 0
    windows: list[SearchWindow] = []
    with VideoReader(video_path) as reader:
        for frame in reader.frames():
            frames += 1
            # Once all four corners are found, the next frames search only around them.
            found = markers.detect_in(frame, windows) if windows else None
            if found is None or fitter.corners_seen(found) < len(fitter.corner_ids):
                found = markers.detect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
            windows = _corner_regions(
                found, fitter.corner_ids, profile.tracking.roi_margin_px, frame.shape[:2]
            )
            if len(windows) < len(fitter.corner_ids):
                windows = []
            any_marker += len(found) > 0
            best_corners = max(best_corners, fitter.corners_seen(found))
            fit = fitter.fit(found)
            if fit is not None:
                fits.append(fit[0])
                errors.append(fit[1])
                if len(fits) >= profile.homography.warmup_frames:
                    break
    if not fits:
        ids = ", ".join(str(i) for i in fitter.corner_ids)
        if not any_marker:
            raise VisionError(
                f"{video_path}: no ArUco markers ({profile.aruco.dictionary}) in any of {frames} frames; "
                "check the camera profile's dictionary"
            )
        raise VisionError(
            f"{video_path}: table corner markers {ids} never all seen (at most {best_corners} of 4 "
            f"in {frames} frames); give a calibration_file in the camera profile"
        )
    h = median_homography(fits)
    return h, {
        "source": "corner_markers",
        "fits": len(fits),
        "reprojection_px": float(np.median(errors)),
    }


def track_video(
    video_path: str | Path,
    profile: CameraProfile | None = None,
    *,
    progress: Progress | None = None,
    detector: Detector | None = None,
) -> Tracks:
    """Track every robot and object of a video; see the module docstring for the strategy.

    Raises :class:`~lfdc.errors.VideoError` for a file that cannot be decoded and
    :class:`~lfdc.errors.VisionError` when the pixels lack what tracking needs.
    """
    profile = profile or default_profile()
    spec = profile.tracking
    h, h_info = fit_table_homography(video_path, profile)
    table = profile.object_profile()
    detector = detector or ColourShapeDetector(table, spec.object_downscale, spec.detection)
    marker_px = _marker_side_px(h, profile)
    markers = MarkerDetector(profile, marker_px)
    fitter = CornerFitter(profile)
    per_frame = profile.homography.mode == "per_frame" and h_info["source"] == "corner_markers"
    alpha = profile.homography.smoothing

    # With a fixed table map a frame's objects depend on nothing but its pixels: they are
    # found a few frames ahead while this thread follows the markers, whose search windows
    # come from the frame before. A per-frame map must come from the markers first.
    def detect(n: int, frame: np.ndarray) -> list[ObjectDetection]:
        return detector.detect(frame, h, with_zones=n % spec.zone_every == 0)

    # OpenCV's own worker threads off while tracking: the decoder, the object finder and
    # the marker search already keep both cores busy, and OpenCV's pool only adds switching
    # (a sixth more CPU per frame).
    with VideoReader(video_path) as reader, opencv_single_threaded():
        fps = reader.fps
        total = reader.announced_frames
        robots = RobotTracker(profile.robots.id_min, profile.robots.id_max, fps, spec)
        objects = ObjectTracker(spec, fps)
        zones = ZoneAccumulator()
        occluders = OccluderMap(
            spec.occluders, (profile.table.width_m, profile.table.height_m), table
        )
        q: dict[str, list] = {k: [] for k in FrameQuality.names() if k != "occluder_cells"}
        # Half a robot search window: half the marker's diagonal, plus the margin.
        half_px = marker_px / math.sqrt(2) + spec.roi_margin_px
        corner_rois: list[SearchWindow] = []
        need_full = True
        size = (reader.width, reader.height)
        n = zone_frames = 0
        stream = _no_detections(reader.frames()) if per_frame else detected_ahead(reader, detect)
        for frame, dets in stream:
            full = need_full or n % spec.full_search_every == 0
            shape = frame.shape[:2]
            if full:
                found = markers.detect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
            else:
                # Only the search windows are converted to grey: most of a frame is never read.
                windows = robots.search_regions(n, half_px, shape) + corner_rois
                found = markers.detect_in(frame, windows)
            if per_frame:  # this frame's markers move the map before anything is placed
                fit = fitter.fit(found)
                if fit is not None:
                    h = normalise((1 - alpha) * h + alpha * fit[0])
                corner_rois = _corner_regions(found, fitter.corner_ids, spec.roi_margin_px, shape)
                dets = detect(n, frame)
            zone_frames += n % spec.zone_every == 0
            # Robots as of the last frame: their bodies are left out of the occluder grid.
            occluders.update(n, frame, h, robots.positions(n))
            seen, robots_missing, lost = robots.update(n, found.ids, found.corners_px, h)
            need_full = lost
            obj_dets = [d for d in dets if d.kind == "object"]
            for d in dets:
                if d.kind == "zone":
                    zones.add(d)
            n_full, n_part, n_missed = objects.update(n, obj_dets, occluders)
            q["full_search"].append(full)
            q["corners_seen"].append(fitter.corners_seen(found) if full or per_frame else -1)
            q["robots_observed"].append(seen)
            q["objects_observed"].append(n_full)
            q["objects_partial"].append(n_part)
            q["tracks_missing"].append(n_missed + robots_missing)
            n += 1
            if progress is not None:
                progress(n, max(total, n))
    zone_tracks = zones.finish(n, 0, zone_frames)
    occluders.finish()
    robot_tracks = robots.finish(n, spec, occluders)
    if not robot_tracks:
        ids = f"{profile.robots.id_min}..{profile.robots.id_max}"
        raise VisionError(
            f"{video_path}: no robot markers (ids {ids}, {profile.aruco.dictionary}) tracked in {n} frames"
        )
    object_tracks = objects.finish(n, table, tuple(zone_tracks), occluders)
    zone_tracks = [replace(z, track_id=len(object_tracks) + k) for k, z in enumerate(zone_tracks)]
    return Tracks(
        source=str(video_path),
        fps=fps,
        frame_count=n,
        image_size=size,
        table_size_m=(profile.table.width_m, profile.table.height_m),
        homography=h,
        robots=tuple(robot_tracks),
        objects=tuple(object_tracks) + tuple(zone_tracks),
        quality=FrameQuality(
            **{k: np.asarray(v) for k, v in q.items()}, occluder_cells=occluders.cells(n)
        ),
        profile_name=profile.name,
        meta={
            "lfdc_version": lfdc.__version__,
            "tracker_revision": TRACKER_REVISION,
            "homography": h_info,
            "homography_mode": profile.homography.mode,
        },
    )


def _no_detections(frames: Iterator[np.ndarray]) -> Iterator[tuple[np.ndarray, list]]:
    """Frames whose objects are found later (after the markers have moved the map)."""
    return ((frame, []) for frame in frames)


def _marker_side_px(h: np.ndarray, profile: CameraProfile) -> float:
    """A robot marker's side in pixels at the table's centre (``h``: pixels -> table)."""
    inv = np.linalg.inv(h)
    cx, cy = profile.table.width_m / 2, profile.table.height_m / 2
    s = profile.robots.size_m
    pts = apply_homography(inv, np.array([[cx - s / 2, cy - s / 2], [cx + s / 2, cy + s / 2]]))
    return float(np.linalg.norm(pts[1] - pts[0])) / math.sqrt(2)


def _corner_regions(
    found: MarkerDetections, corner_ids: tuple[int, ...], margin: int, shape: tuple[int, int]
) -> list[SearchWindow]:
    """Windows around the corner markers just seen, for per-frame homography updates."""
    hh, ww = shape
    out = []
    for i, c in found.as_dict().items():
        if i in corner_ids:
            x0, y0 = c.min(axis=0) - margin
            x1, y1 = c.max(axis=0) + margin
            out.append(
                SearchWindow(
                    int(max(x0, 0)), int(max(y0, 0)), int(min(x1, ww)), int(min(y1, hh)), i
                )
            )
    return out
