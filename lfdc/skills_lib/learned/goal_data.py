"""The goal classifier's dataset: crops of demo frames labelled by their compiled keypoints,
plus rendered hard negatives, split train/validation by demo.

Frames after the learned segment's end keypoint show the goal reached (1), frames before it
do not (0). A frame before the keypoint whose tracked object already (nearly) meets the goal
looks like a goal frame; it is left out rather than taught as a miss (a push that stalls at
the zone's edge before its last nudge shows this for seconds).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from lfdc.errors import VideoError
from lfdc.skills_lib.learned.goal_demo import GoalDemo
from lfdc.skills_lib.learned.goal_render import NEAR_WINDOW_S, NEGATIVE_FRACTION, render_examples
from lfdc.skills_lib.learned.goal_view import GoalView

# A frame before the end keypoint with the object this close to its end pose is ambiguous.
AMBIGUOUS_END_M = 0.01
# The view reaches this many object sizes past the zone's edge (transport), or past the
# object's half diagonal (rotate): room to see a box short of, or past, its goal.
VIEW_MARGIN_SIZES = 0.75
ROTATE_VIEW_MARGIN_M = 0.012
SOURCE_REAL, SOURCE_RENDERED = 0, 1


@dataclass(frozen=True)
class SampleCounts:
    """How many examples one demo gives, of each sort."""

    goal_frames: int = 24  # real frames after the end keypoint
    near_frames: int = 16  # real frames in the last NEAR_WINDOW_S before it
    early_frames: int = 12  # real frames earlier still
    rendered: int = 32  # rendered, half positive


@dataclass(frozen=True)
class GoalDataset:
    """Crops with labels, the demo each came from, real or rendered, and their kind."""

    crops: np.ndarray  # (N, S, S, 3) uint8
    labels: np.ndarray  # (N,) int64
    demo_index: np.ndarray  # (N,) int64
    source: np.ndarray  # (N,) int64: SOURCE_REAL or SOURCE_RENDERED
    kinds: tuple[str, ...]

    def subset(self, mask: np.ndarray) -> GoalDataset:
        """The examples where ``mask`` holds."""
        idx = np.flatnonzero(mask)
        return GoalDataset(
            self.crops[idx],
            self.labels[idx],
            self.demo_index[idx],
            self.source[idx],
            tuple(self.kinds[i] for i in idx),
        )

    def __len__(self) -> int:
        return int(self.labels.shape[0])


def view_half_extent_m(demos: list[GoalDemo]) -> float:
    """One view size for every demo (cm-rounded): the largest zone or object, plus margin."""
    sizes = []
    for d in demos:
        box = float(d.object_track.size_m[0])
        if d.zone_track is not None:
            sizes.append(max(d.zone_track.size_m) / 2 + VIEW_MARGIN_SIZES * box)
        else:
            sizes.append(box * math.sqrt(0.5) + ROTATE_VIEW_MARGIN_M)
    return math.ceil(max(sizes) * 100) / 100


def demo_view(demo: GoalDemo, half_extent_m: float, size_px: int) -> GoalView:
    """The view of ``demo``'s goal."""
    return GoalView(demo.view_centre_xy, demo.view_heading_rad, half_extent_m, size_px)


def _ambiguous(demo: GoalDemo, frame: int, end_pose: np.ndarray) -> bool:
    """A frame before the keypoint that a camera cannot tell from a goal frame (or unseen)."""
    pose = demo.object_pose(frame)
    if not np.all(np.isfinite(pose[:2])):
        return True
    if demo.meets_goal(pose, NEGATIVE_FRACTION):
        return True
    near_end = math.hypot(*(pose[:2] - end_pose[:2])) <= AMBIGUOUS_END_M
    if demo.goal_theta is not None:
        turn = abs(math.remainder(float(pose[2] - end_pose[2]), 2 * math.pi))
        near_end = near_end and turn <= NEGATIVE_FRACTION * demo.rotation_tolerance_rad
    return near_end


def _pick(rng: np.random.Generator, frames: list[int], n: int) -> list[int]:
    if len(frames) <= n:
        return frames
    return sorted(int(f) for f in rng.choice(frames, n, replace=False))


def real_frames(
    demo: GoalDemo, counts: SampleCounts, rng: np.random.Generator
) -> dict[int, tuple[int, str]]:
    """Frame -> (label, kind) for the real frames ``demo`` gives."""
    end = demo.end_frame
    end_pose = demo.object_pose(min(end + 1, demo.frame_count - 1))
    near_start = max(0, end - int(NEAR_WINDOW_S * demo.tracks.fps))
    near = [f for f in range(near_start, end) if not _ambiguous(demo, f, end_pose)]
    early = [f for f in range(near_start) if not _ambiguous(demo, f, end_pose)]
    # goal frames whose tracked pose clearly misses the goal (a box nudged on by the
    # detaching robots) are left out too: the keypoint and the pixels disagree there
    goal = [
        f
        for f in range(end + 1, demo.frame_count)
        if demo.meets_goal(demo.object_pose(f), NEGATIVE_FRACTION)
    ]
    out: dict[int, tuple[int, str]] = {}
    for frames, label, kind, n in (
        (goal, 1, "goal", counts.goal_frames),
        (near, 0, "near", counts.near_frames),
        (early, 0, "early", counts.early_frames),
    ):
        for f in _pick(rng, frames, n):
            out[f] = (label, kind)
    return out


def read_crops(demo: GoalDemo, frames: list[int], view: GoalView) -> np.ndarray:
    """Crops of the given frames of ``demo``'s video (decoded once, in order)."""
    cap = cv2.VideoCapture(str(demo.video))
    if not cap.isOpened():
        raise VideoError(f"{demo.video}: cannot open the demo video")
    wanted = set(frames)
    crops: dict[int, np.ndarray] = {}
    k = 0
    try:
        while len(crops) < len(wanted):
            ok, frame = cap.read()
            if not ok:
                break
            if k in wanted:
                crops[k] = view.crop(frame, demo.table_to_pixel)
            k += 1
    finally:
        cap.release()
    if len(crops) < len(wanted):
        raise VideoError(f"{demo.video}: video ended at frame {k}, before frame {max(wanted)}")
    return np.array([crops[f] for f in frames], dtype=np.uint8)


def build_dataset(
    demos: list[GoalDemo],
    half_extent_m: float,
    size_px: int,
    seed: int,
    counts: SampleCounts | None = None,
) -> GoalDataset:
    """Every demo's real and rendered examples, in demo order (deterministic in ``seed``)."""
    counts = counts or SampleCounts()
    parts: list[GoalDataset] = []
    for i, demo in enumerate(demos):
        rng = np.random.default_rng([seed, i])
        picked = real_frames(demo, counts, rng)
        frames = sorted(picked)
        real = read_crops(demo, frames, demo_view(demo, half_extent_m, size_px))
        rendered = render_examples(
            demo, half_extent_m, size_px, counts.rendered, int(rng.integers(1 << 31))
        )
        n_real, n_ren = len(frames), len(rendered.labels)
        parts.append(
            GoalDataset(
                np.concatenate([real.reshape(-1, size_px, size_px, 3), rendered.crops]),
                np.array([picked[f][0] for f in frames] + list(rendered.labels), np.int64),
                np.full(n_real + n_ren, i, np.int64),
                np.array([SOURCE_REAL] * n_real + [SOURCE_RENDERED] * n_ren, np.int64),
                tuple([picked[f][1] for f in frames] + rendered.kinds),
            )
        )
    return concat(parts, size_px)


def concat(parts: list[GoalDataset], size_px: int) -> GoalDataset:
    """One dataset of several."""
    if not parts:
        return GoalDataset(
            np.zeros((0, size_px, size_px, 3), np.uint8),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
            np.zeros(0, np.int64),
            (),
        )
    return GoalDataset(
        np.concatenate([p.crops for p in parts]),
        np.concatenate([p.labels for p in parts]),
        np.concatenate([p.demo_index for p in parts]),
        np.concatenate([p.source for p in parts]),
        tuple(k for p in parts for k in p.kinds),
    )
