"""Occluders: large things in front of the table that are not tracked (a hand, an arm).

An object that vanishes under a hand has not left the table, and one half covered by it
has not moved: the tracker needs to tell a hidden object from a gone one. Each frame is
judged on a coarse grid over the table (``cell_m`` per cell, in table metres, so queries
need no homography). A cell is foreign when its chromaticity (each channel over their
sum, which uneven light leaves alone) is far from the table's own, the median over the
grid, and unusual when it is far from the cell's own usual look, a running median of what
the cell showed. Cells of what is tracked are left out: those in the colour of an object
of the profile's table (with the cell around each, its blurred edge) and those around each
robot. Foreign, unusual regions of at least ``min_area_m2`` are occluders: a pale goal
zone is foreign but usual, a hand passing over it is both. The usual look starts as the
table's colour everywhere (a hand there from the first frame shows) and learns fast over
the first frames, which are judged again once it has (a zone is not a hand). A hand over
a zone painted nearly the hand's own colour (pale orange) is missed there.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from lfdc.compiler.vision.profile import ObjectProfile, OccluderSpec

_ONES = np.ones((1, 3), np.float32)
_KERNEL = np.ones((3, 3), np.uint8)
# A cell's usual look moves by STEP_0 / frame levels a frame in the first LEARN_FRAMES
# frames (together ~90 levels: a zone's colour is learnt), then by STEP levels: a hand
# resting on the table for seconds stays unusual.
_LEARN_FRAMES = 8
_MEDIAN_STEP_0 = 32.0
_MEDIAN_STEP = 0.25
_REF_EVERY = 15  # frames between estimates of the table's colour (it does not change)


class OccluderMap:
    """Per-frame occluder masks on a table grid, kept for the whole video.

    :meth:`update` once per frame (then ``current`` is that frame's mask, for the live
    tracker), :meth:`finish` after the last, :meth:`covers` any time. Only frames with an
    occluder keep a mask (4.8 kB each for an 80 x 60 cm table).
    """

    def __init__(
        self, spec: OccluderSpec, table_size_m: tuple[float, float], objects: ObjectProfile
    ) -> None:
        self.spec = spec
        self.cell = spec.cell_m
        self.cols = max(round(table_size_m[0] / self.cell), 1)
        self.rows = max(round(table_size_m[1] / self.cell), 1)
        self.masks: dict[int, np.ndarray] = {}
        self.current: np.ndarray | None = None
        self._frames = 0
        self._judged = 0
        self._bg: np.ndarray | None = None  # each cell's usual look, BGR
        self._min_cells = max(math.ceil(spec.min_area_m2 / self.cell**2), 1)
        self._h_key: np.ndarray | None = None
        self._to_grid = np.eye(3)
        self._offset = np.eye(3, dtype=np.float32)
        self._table = np.full(3, 1 / 3, np.float32)  # the table's chromaticity (B, G, R)
        self._early: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
        # The table's rim (its frame, the corner markers' white borders) is not table colour.
        edge = max(math.ceil(spec.edge_m / self.cell), 0)
        self._inside = np.zeros((self.rows, self.cols), bool)
        self._inside[edge : self.rows - edge, edge : self.cols - edge] = True
        self._distances: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        # Object colours as per-hue bounds on saturation and value: lookup tables over hue
        # (cv2.LUT wants 256 entries; lo > hi where no object colour has that hue).
        self._luts = [np.full(256, v, np.uint8) for v in (255, 0, 255, 0)]
        for rng in objects.colours.values():
            for a, b in rng.hue:
                for lut, bound, pick in zip(
                    self._luts, (*rng.sat, *rng.val), (min, max, min, max), strict=True
                ):
                    lut[a : b + 1] = [pick(int(v), bound) for v in lut[a : b + 1]]

    def _grid_map(self, h: np.ndarray) -> np.ndarray:
        """Image pixels -> cells of a grid twice as fine (table metres, then cells)."""
        k = 2.0 / self.cell
        return np.array([[k, 0, -0.5], [0, k, -0.5], [0, 0, 1]], np.float64) @ h

    def update(
        self,
        frame: int,
        image_bgr: np.ndarray,
        pixel_to_table: np.ndarray,
        robots: list[tuple[float, float]],
    ) -> None:
        """Judge frame number ``frame`` (frames come in order, from 0)."""
        if frame != self._frames:
            raise ValueError(f"frame {frame} out of order (expected {self._frames})")
        self._frames += 1
        if not self.spec.enabled:
            return
        if frame % self.spec.every_frames:
            if self.current is not None:
                self.masks[frame] = self.current
            return
        self._judged += 1
        if self._h_key is None or not np.array_equal(self._h_key, pixel_to_table):
            self._h_key = pixel_to_table.copy()
            self._to_grid = self._grid_map(pixel_to_table)
        # Sampled at twice the grid's resolution, then averaged: each cell blends sixteen
        # pixels spread over it (and averages the camera noise away).
        fine = cv2.warpPerspective(
            image_bgr, self._to_grid, (2 * self.cols, 2 * self.rows), flags=cv2.INTER_LINEAR
        )
        grid8 = cv2.resize(fine, (self.cols, self.rows), interpolation=cv2.INTER_AREA)
        grid = grid8.astype(np.float32)
        if frame % _REF_EVERY == 0:  # the table's colour: median chromaticity, every 3rd cell
            sample = grid[1::3, 1::3][self._inside[1::3, 1::3]]
            ref = np.median(sample / np.maximum(sample.sum(axis=1, keepdims=True), 1.0), axis=0)
            self._offset = (np.eye(3) - np.outer(ref, np.ones(3))).astype(np.float32)
            self._table = ref.astype(np.float32)
        # |colour - ref * brightness| > min_chroma * brightness, without dividing per cell.
        off = cv2.transform(grid, self._offset)
        total = cv2.transform(grid, _ONES)
        far = cv2.transform(off * off, _ONES) > (self.spec.min_chroma**2) * total * total
        hue, sat, val = cv2.split(cv2.cvtColor(grid8, cv2.COLOR_BGR2HSV))
        s_lo, s_hi, v_lo, v_hi = (cv2.LUT(hue, lut) for lut in self._luts)
        painted = (sat >= s_lo) & (sat <= s_hi) & (val >= v_lo) & (val <= v_hi)
        tracked = cv2.dilate(painted.astype(np.uint8), _KERNEL)
        r = math.ceil(self.spec.robot_clear_m / self.cell)
        for x, y in robots:
            cv2.circle(tracked, (int(x / self.cell), int(y / self.cell)), r, 1, -1)
        candidate = far & self._inside & (tracked == 0)
        if self._bg is None:  # the table everywhere: a hand there from the start shows
            self._bg = total[..., None] * self._table
        mask = self._judge(grid, total, candidate)
        self._learn(grid, far, self._inside & (tracked == 0))
        self.current = mask
        if mask is not None:
            self.masks[frame] = mask
        if self._judged < _LEARN_FRAMES:  # zones not learnt yet: judged again once they are
            self._early.append((frame, grid, total, candidate))
        elif self._judged == _LEARN_FRAMES:
            self._judge_early()

    def _judge_early(self) -> None:
        """Judge the first frames again against what has been learnt since."""
        for frame, *args in self._early:
            mask = self._judge(*args)
            for f in range(frame, frame + self.spec.every_frames):
                self.masks.pop(f, None)
                if mask is not None and f < self._frames:
                    self.masks[f] = mask
        self._early = []

    def _judge(
        self, grid: np.ndarray, total: np.ndarray, candidate: np.ndarray
    ) -> np.ndarray | None:
        """The occluders among the ``candidate`` cells: unlike their usual look (a hand
        over a pale zone is foreign, the zone is not), in large enough regions."""
        assert self._bg is not None
        # The usual look scaled to this brightness, then the same test as for the table.
        scale = total / np.maximum(cv2.transform(self._bg, _ONES), 1.0)
        off_usual = grid - self._bg * scale[..., None]
        unusual = (
            cv2.transform(off_usual * off_usual, _ONES) > (self.spec.min_chroma**2) * total * total
        )
        return self._large((candidate & unusual).astype(np.uint8))

    def _learn(self, grid: np.ndarray, far: np.ndarray, open_: np.ndarray) -> None:
        """Update each open cell's usual look: at once where it shows the table, else as a
        running median (a step of a few levels towards what it shows), so a passing hand
        barely moves it while a zone's colour is learnt in the first frames."""
        step = _MEDIAN_STEP_0 / self._judged if self._judged <= _LEARN_FRAMES else _MEDIAN_STEP
        bg = self._bg
        # OpenCV, not numpy: a scalar per channel and a one-channel mask, four times faster.
        toward = cv2.max(cv2.min(cv2.subtract(grid, bg), (step,) * 4), (-step,) * 4)
        cv2.copyTo(cv2.add(bg, toward), open_.astype(np.uint8), bg)
        cv2.copyTo(grid, (open_ & ~far).astype(np.uint8), bg)

    def finish(self) -> None:
        """End of the video: the per-frame masks stay, the live state goes."""
        self._judge_early()  # a video shorter than the learning
        self.current, self._bg = None, None

    def _large(self, grid: np.ndarray) -> np.ndarray | None:
        """The connected regions of ``grid`` (0/1 cells) at least ``min_area_m2`` large."""
        if cv2.countNonZero(grid) < self._min_cells:
            return None
        _, labels, stats, _ = cv2.connectedComponentsWithStats(grid, connectivity=8)
        big = stats[:, cv2.CC_STAT_AREA] >= self._min_cells
        big[0] = False  # the background
        return big[labels] if big.any() else None

    def covers(self, frame: int | None, x: float, y: float, radius_m: float) -> bool:
        """Whether an occluder in ``frame`` (None: the latest, as judged so far) reaches
        within ``radius_m`` of table point (x, y) (to the cell: ``cell_m``)."""
        mask = self.current if frame is None else self.masks.get(frame)
        if mask is None or not (math.isfinite(x) and math.isfinite(y)):
            return False
        col, row = int(x / self.cell), int(y / self.cell)
        if not (0 <= col < self.cols and 0 <= row < self.rows):
            return False
        return bool(self._distance(mask)[row, col] <= radius_m / self.cell + 0.5)

    def _distance(self, mask: np.ndarray) -> np.ndarray:
        """Cells from each cell to the nearest occluder cell, computed once a mask (the
        frames between two judgements share theirs)."""
        cached = self._distances.get(id(mask))
        if cached is None:
            free = (~mask).astype(np.uint8)
            cached = (mask, cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE))
            self._distances[id(mask)] = cached  # the mask kept with it: its id stays unique
        return cached[1]

    def frames(self) -> np.ndarray:
        """Sorted frames that hold an occluder."""
        return np.array(sorted(self.masks), dtype=np.int64)

    def cells(self, n: int) -> np.ndarray:
        """Cells covered by occluders in each of ``n`` frames."""
        out = np.zeros(n, dtype=np.int32)
        for f, mask in self.masks.items():
            if f < n:
                out[f] = int(mask.sum())
        return out
