"""The map from image pixels to table metres, fitted from the four corner markers.

Why the median: a fit from one frame carries that frame's corner noise (and, when a hand
grazes a marker, a bad corner). With a fixed camera the element-wise median of the fits of
the first frames that show all four markers is both steadier and robust to one bad frame.
"""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np

from lfdc.compiler.vision.aruco import MarkerDetections
from lfdc.compiler.vision.profile import CameraProfile
from lfdc.errors import VisionError


def apply_homography(h: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map ``(..., 2)`` points through the 3x3 ``h``; returns the same shape, float64."""
    pts = np.asarray(points, dtype=np.float64)
    if pts.size == 0:
        return pts.copy()
    # OpenCV's loop: a sixth of the time of numpy's for the few dozen points of an outline.
    out = cv2.perspectiveTransform(pts.reshape(-1, 1, 2), np.asarray(h, dtype=np.float64))
    return out.reshape(pts.shape)


def map_point(h: np.ndarray, x: float, y: float) -> tuple[float, float]:
    """One point through ``h``: plain floats, for the per-object hot path."""
    a, b, c, d, e, f, g, k, m = h.ravel().tolist()
    w = g * x + k * y + m
    return (a * x + b * y + c) / w, (d * x + e * y + f) / w


def normalise(h: np.ndarray) -> np.ndarray:
    """Scale so ``h[2, 2] == 1`` (the form that can be averaged element-wise)."""
    return np.asarray(h, dtype=np.float64) / float(h[2, 2])


class CornerFitter:
    """Fits pixel -> table homographies from the table's corner markers."""

    def __init__(self, profile: CameraProfile) -> None:
        self._table_pts = {
            k: np.asarray(v, dtype=np.float64) for k, v in profile.corner_points_table().items()
        }
        self.corner_ids = tuple(self._table_pts)
        self.max_reprojection_px = profile.homography.max_reprojection_px

    def corners_seen(self, markers: MarkerDetections) -> int:
        """How many of the four corner markers are in ``markers``."""
        return int(np.isin(markers.ids, self.corner_ids).sum())

    def fit(self, markers: MarkerDetections) -> tuple[np.ndarray, float] | None:
        """The homography from all 16 corner points, and its RMS reprojection error in pixels.

        ``None`` unless all four corner markers are visible and the fit is consistent.
        """
        found = markers.as_dict()
        if not all(i in found for i in self.corner_ids):
            return None
        px = np.concatenate([found[i] for i in self.corner_ids]).astype(np.float64)
        table = np.concatenate([self._table_pts[i] for i in self.corner_ids])
        h, _ = cv2.findHomography(px, table, 0)
        if h is None or not np.all(np.isfinite(h)) or abs(h[2, 2]) < 1e-12:
            return None
        h = normalise(h)
        back = apply_homography(np.linalg.inv(h), table)
        err = float(np.sqrt(np.mean(np.sum((back - px) ** 2, axis=1))))
        if err > self.max_reprojection_px:
            return None
        return h, err


def median_homography(fits: list[np.ndarray]) -> np.ndarray:
    """Element-wise median of normalised homographies."""
    return normalise(np.median(np.stack([normalise(h) for h in fits]), axis=0))


def load_calibration(path: str | Path) -> np.ndarray:
    """A 3x3 pixel -> table homography from a JSON or YAML file with key ``homography``."""
    from lfdc.dsl.limits import read_text
    from lfdc.dsl.yamlio import parse_yaml_text, to_plain
    from lfdc.errors import FileFormatError

    p = Path(path)
    try:  # the limits every file lfdc reads has: no FIFO, no billion laughs
        text = read_text(p, FileFormatError)
        data = (
            json.loads(text)
            if p.suffix.lower() == ".json"
            else to_plain(parse_yaml_text(text, str(p), FileFormatError))
        )
    except FileFormatError as exc:
        raise VisionError(f"{exc} (a calibration file)") from None
    except ValueError as exc:
        raise VisionError(f"{p}: calibration file is not JSON: {exc}") from None
    try:
        h = np.asarray(data["homography"], dtype=np.float64)
    except Exception as exc:
        raise VisionError(f"{p}: calibration file needs a 3x3 'homography' list: {exc}") from None
    if h.shape != (3, 3) or not np.all(np.isfinite(h)) or abs(np.linalg.det(h)) < 1e-18:
        raise VisionError(f"{p}: 'homography' must be a finite, invertible 3x3 matrix")
    return normalise(h)


def metres_per_pixel(h: np.ndarray, at_px: tuple[float, float]) -> float:
    """Local scale of ``h`` near ``at_px`` (mean of the x and y steps of one pixel)."""
    x, y = at_px
    pts = apply_homography(h, np.array([[x, y], [x + 1.0, y], [x, y + 1.0]]))
    return float((np.linalg.norm(pts[1] - pts[0]) + np.linalg.norm(pts[2] - pts[0])) / 2)
