"""Occluders: large things in front of the table that are not tracked (a hand, an arm).

An object that vanishes under a hand has not left the table, and one half covered by it
has not moved: the tracker needs to tell a hidden object from a gone one. Each frame is
judged on a coarse grid over the table (``cell_m`` per cell, in table metres, so queries
need no homography). A cell is foreign when its chromaticity (each channel over their
sum, which uneven light leaves alone) is far from the table's own, the median over the
grid. Cells of what is tracked are left out: those in the colour of an object of the
profile's table (with the cell around each, its blurred edge) and those around each
robot. Cells foreign in most frames are static (paint or tape on the table), and so are
the goal zones found over the whole video (a pale zone and a hand can share a colour, but
not a lifetime); the foreign regions of at least ``min_area_m2`` off them are occluders.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import cv2
import numpy as np

from lfdc.compiler.tracks import ObjectTrack
from lfdc.compiler.vision.profile import ObjectProfile, OccluderSpec

# The frame is warped onto a grid this much finer, then averaged down to the cells: each
# cell then averages many pixels (and the camera noise with them) instead of sampling one.
_FINE = 2
_ONES = np.ones((1, 3), np.float32)
_KERNEL = np.ones((3, 3), np.uint8)
_WARMUP = 30  # frames before the live judgement trusts what it saw as static
_REF_EVERY = 15  # frames between estimates of the table's colour (it does not change)


class OccluderMap:
    """Per-frame occluder masks on a table grid, kept for the whole video.

    :meth:`update` once per frame, :meth:`finish` once after the last, then
    :meth:`covers`. Each frame's foreign cells are kept as packed bits (600 bytes for an
    80 x 60 cm table); after :meth:`finish` only frames with an occluder keep a mask.
    """

    def __init__(
        self, spec: OccluderSpec, table_size_m: tuple[float, float], objects: ObjectProfile
    ) -> None:
        self.spec = spec
        self.cell = spec.cell_m
        self.cols = max(round(table_size_m[0] / self.cell), 1)
        self.rows = max(round(table_size_m[1] / self.cell), 1)
        self.masks: dict[int, np.ndarray] = {}
        # The latest frame's occluders, judged against what was static so far (for the
        # live tracker, which cannot wait for the end of the video).
        self.current: np.ndarray | None = None
        self._foreign: list[np.ndarray] = []
        self._count = np.zeros((self.rows, self.cols), np.int32)  # frames foreign
        self._min_cells = max(math.ceil(spec.min_area_m2 / self.cell**2), 1)
        self._h_key: np.ndarray | None = None
        self._to_grid = np.eye(3)
        self._offset = np.eye(3, dtype=np.float32)
        # The table's rim (its frame, the corner markers' white borders) is not table colour.
        edge = max(math.ceil(spec.edge_m / self.cell), 0)
        self._inside = np.zeros((self.rows, self.cols), bool)
        self._inside[edge : self.rows - edge, edge : self.cols - edge] = True
        self._gy, self._gx = np.mgrid[0 : self.rows, 0 : self.cols]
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
        """Image pixels -> fine grid cells (table metres, then cells)."""
        k = _FINE / self.cell
        return np.array([[k, 0, -0.5], [0, k, -0.5], [0, 0, 1]], np.float64) @ h

    def update(
        self,
        frame: int,
        image_bgr: np.ndarray,
        pixel_to_table: np.ndarray,
        robots_xy: list[tuple[float, float]],
    ) -> None:
        """Judge frame number ``frame`` (frames come in order, from 0)."""
        if frame != len(self._foreign):
            raise ValueError(f"frame {frame} out of order (expected {len(self._foreign)})")
        if not self.spec.enabled:
            self._foreign.append(np.zeros(0, np.uint8))
            return
        if self._h_key is None or not np.array_equal(self._h_key, pixel_to_table):
            self._h_key = pixel_to_table.copy()
            self._to_grid = self._grid_map(pixel_to_table)
        fine = cv2.warpPerspective(
            image_bgr, self._to_grid, (self.cols * _FINE, self.rows * _FINE), flags=cv2.INTER_LINEAR
        )
        grid8 = cv2.resize(fine, (self.cols, self.rows), interpolation=cv2.INTER_AREA)
        grid = grid8.astype(np.float32)
        if frame % _REF_EVERY == 0:  # the table's colour: median chromaticity, every 3rd cell
            sample = grid[1::3, 1::3][self._inside[1::3, 1::3]]
            ref = np.median(sample / np.maximum(sample.sum(axis=1, keepdims=True), 1.0), axis=0)
            self._offset = (np.eye(3) - np.outer(ref, np.ones(3))).astype(np.float32)
        # |colour - ref * brightness| > min_chroma * brightness, without dividing per cell.
        off = cv2.transform(grid, self._offset)
        total = cv2.transform(grid, _ONES)
        far = cv2.transform(off * off, _ONES) > (self.spec.min_chroma**2) * total * total
        hue, sat, val = cv2.split(cv2.cvtColor(grid8, cv2.COLOR_BGR2HSV))
        s_lo, s_hi, v_lo, v_hi = (cv2.LUT(hue, lut) for lut in self._luts)
        painted = (sat >= s_lo) & (sat <= s_hi) & (val >= v_lo) & (val <= v_hi)
        tracked = cv2.dilate(painted.astype(np.uint8), _KERNEL)
        r = math.ceil(self.spec.robot_clear_m / self.cell)
        for x, y in robots_xy:
            cv2.circle(tracked, (int(x / self.cell), int(y / self.cell)), r, 1, -1)
        keep = (far & self._inside & (tracked == 0)).astype(np.uint8)
        self._foreign.append(np.packbits(keep))
        self._count += keep
        seen = len(self._foreign)
        # What is static takes a while to tell: until then, every large region counts.
        self.current = self._large(keep, self._count * 2 > seen if seen >= _WARMUP else None)

    def finish(self, zones: Sequence[ObjectTrack] = ()) -> None:
        """Leave out what is foreign in most frames and the ``zones`` (an object resting
        on one for most of the video hides it), and keep the large regions left, per frame."""
        self.masks, self.current = {}, None
        if not self.spec.enabled or not self._foreign:
            return
        static = (self._count * 2 > len(self._foreign)).astype(np.uint8)
        for z in zones:
            turn = float(z.theta[0]) if math.isfinite(z.theta[0]) else 0.0  # round: its box
            c, s = math.cos(turn), math.sin(turn)
            a, b = z.size_m[0] / 2, z.size_m[1] / 2
            corners = [(x0 * a, y0 * b) for x0, y0 in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
            cells = [
                (
                    (float(z.x[0]) + c * u - s * v) / self.cell - 0.5,
                    (float(z.y[0]) + s * u + c * v) / self.cell - 0.5,
                )
                for u, v in corners
            ]
            cv2.fillPoly(static, [np.round(np.array(cells)).astype(np.int32)], 1)
        static = cv2.dilate(static, _KERNEL) > 0
        for frame, bits in enumerate(self._foreign):
            keep = np.unpackbits(bits, count=self.rows * self.cols).reshape(self.rows, self.cols)
            mask = self._large(keep, static)
            if mask is not None:
                self.masks[frame] = mask
        self._foreign = []

    def _large(self, foreign: np.ndarray, static: np.ndarray | None) -> np.ndarray | None:
        """The regions of ``foreign`` (0/1 cells) off ``static`` at least ``min_area_m2`` large."""
        grid = foreign if static is None else foreign & ~static
        if cv2.countNonZero(grid) < self._min_cells:
            return None
        n, labels, stats, _ = cv2.connectedComponentsWithStats(grid, connectivity=8)
        big = [k for k in range(1, n) if stats[k, cv2.CC_STAT_AREA] >= self._min_cells]
        return np.isin(labels, big) if big else None

    def covers(self, frame: int | None, x: float, y: float, radius_m: float) -> bool:
        """Whether an occluder in ``frame`` (None: the latest, as judged so far) reaches
        within ``radius_m`` of table point (x, y)."""
        mask = self.current if frame is None else self.masks.get(frame)
        if mask is None or not (math.isfinite(x) and math.isfinite(y)):
            return False
        r = radius_m / self.cell + 0.5
        cx, cy = x / self.cell - 0.5, y / self.cell - 0.5
        x0, x1 = max(int(cx - r), 0), min(int(cx + r) + 1, self.cols)
        y0, y1 = max(int(cy - r), 0), min(int(cy + r) + 1, self.rows)
        if x0 >= x1 or y0 >= y1:
            return False
        win = mask[y0:y1, x0:x1]
        near = (self._gx[y0:y1, x0:x1] - cx) ** 2 + (self._gy[y0:y1, x0:x1] - cy) ** 2 <= r * r
        return bool((win & near).any())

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
