"""The goal classifier's view: a square patch of the table around the goal, in its own frame.

The classifier never sees the whole frame: a fixed-size crop, resampled through the table ->
pixel homography, makes the goal look the same wherever it lies on the table and however the
camera is tilted. Transport views sit on the zone (heading 0); rotate views sit on the box's
pose at the segment's start and turn with it, so "turned half round" always looks alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

# The crop is warped at this many times its size, then area-averaged down: a plain bilinear
# warp that shrinks the frame ~2x would alias the box's edges and the white dot.
SUPERSAMPLE = 2


@dataclass(frozen=True)
class GoalView:
    """Where the classifier looks: centre (table m), heading (rad), half side (m), pixels."""

    centre_xy: tuple[float, float]
    heading_rad: float
    half_extent_m: float
    size_px: int

    def __post_init__(self) -> None:
        if self.half_extent_m <= 0 or self.size_px < 4:
            raise ValueError(
                f"GoalView needs half_extent_m > 0 and size_px >= 4, got "
                f"{self.half_extent_m} and {self.size_px}"
            )

    def crop_to_table(self, size_px: int | None = None) -> np.ndarray:
        """3x3 map from crop pixels (u right, v down, centres at integers) to table metres.

        The view's +x (its heading) points right in the crop and its +y up, as in the frame.
        """
        s = self.size_px if size_px is None else size_px
        m_per_px = 2.0 * self.half_extent_m / s
        c = (s - 1) / 2.0
        local = np.array(
            [[m_per_px, 0.0, -m_per_px * c], [0.0, -m_per_px, m_per_px * c], [0, 0, 1]]
        )
        co, si = math.cos(self.heading_rad), math.sin(self.heading_rad)
        place = np.array([[co, -si, self.centre_xy[0]], [si, co, self.centre_xy[1]], [0, 0, 1]])
        return place @ local

    def crop(self, frame_bgr: np.ndarray, table_to_pixel: np.ndarray) -> np.ndarray:
        """The (size_px, size_px, 3) uint8 patch of ``frame_bgr`` this view covers."""
        big = self.size_px * SUPERSAMPLE
        crop_to_frame = np.asarray(table_to_pixel, dtype=np.float64) @ self.crop_to_table(big)
        patch = cv2.warpPerspective(
            frame_bgr,
            crop_to_frame,
            (big, big),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
        return cv2.resize(patch, (self.size_px, self.size_px), interpolation=cv2.INTER_AREA)

    def moved(self, dx_m: float = 0.0, dy_m: float = 0.0, dtheta_rad: float = 0.0) -> GoalView:
        """The same view shifted (table metres) and turned: for augmentation and tests."""
        x, y = self.centre_xy
        return GoalView(
            (x + dx_m, y + dy_m), self.heading_rad + dtheta_rad, self.half_extent_m, self.size_px
        )


def table_to_pixel_from_tracks(pixel_to_table: np.ndarray) -> np.ndarray:
    """The table -> pixel map from the compiler's fitted pixel -> table homography."""
    h = np.linalg.inv(np.asarray(pixel_to_table, dtype=np.float64))
    return h / h[2, 2]
