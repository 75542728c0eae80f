"""ArUco marker detection, configured from a camera profile (OpenCV 5 API)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np

from lfdc.compiler.vision.profile import ArucoSpec, CameraProfile
from lfdc.markers import aruco_dictionary

_REFINE = {
    "none": cv2.aruco.CORNER_REFINE_NONE,
    "subpix": cv2.aruco.CORNER_REFINE_SUBPIX,
    "contour": cv2.aruco.CORNER_REFINE_CONTOUR,
    "apriltag": cv2.aruco.CORNER_REFINE_APRILTAG,
}


@dataclass(frozen=True)
class MarkerDetections:
    """Markers found in one image: ``ids`` (n,), ``corners_px`` (n, 4, 2) in OpenCV order."""

    ids: np.ndarray
    corners_px: np.ndarray

    def __len__(self) -> int:
        return int(self.ids.shape[0])

    def as_dict(self) -> dict[int, np.ndarray]:
        """id -> corners; of repeated ids the last one wins (use for unique markers only)."""
        return {int(i): c for i, c in zip(self.ids, self.corners_px, strict=True)}


class SearchWindow(NamedTuple):
    """A region ``[x0, x1) x [y0, y1)`` of an image expected to hold marker ``marker_id``
    (None: any marker)."""

    x0: int
    y0: int
    x1: int
    y1: int
    marker_id: int | None = None


def detector_parameters(spec: ArucoSpec) -> cv2.aruco.DetectorParameters:
    """DetectorParameters from the profile's tuning."""
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = _REFINE[spec.corner_refinement]
    params.perspectiveRemoveIgnoredMarginPerCell = spec.perspective_remove_ignored_margin_per_cell
    params.errorCorrectionRate = spec.error_correction_rate
    params.adaptiveThreshWinSizeMin = spec.adaptive_thresh_win_size_min
    params.adaptiveThreshWinSizeMax = max(
        spec.adaptive_thresh_win_size_max, spec.adaptive_thresh_win_size_min
    )
    params.adaptiveThreshWinSizeStep = spec.adaptive_thresh_win_size_step
    params.minMarkerPerimeterRate = spec.min_marker_perimeter_rate
    return params


class MarkerDetector:
    """Finds the markers of one dictionary in grey images, whole or in windows.

    Given the markers' side in pixels, search windows are thresholded once first, with an
    adaptive window of a quarter of a side (5 px for 20 px markers: a bit and a half), at
    half the cost of the profile's range of windows. A search window where that misses its
    marker (about one in ten, on noisy or blurred footage) is searched again with the whole
    range. Whole images always get the whole range: a single threshold misses some markers
    every time, and a robot first seen in a whole-image look would be found seconds late.
    """

    def __init__(self, profile: CameraProfile, marker_px: float | None = None) -> None:
        dictionary = aruco_dictionary(profile.aruco.dictionary, profile.base_dir)
        self._detector = cv2.aruco.ArucoDetector(dictionary, detector_parameters(profile.aruco))
        # Windows are small, so the perimeter rate (relative to the image) is set per window:
        # detectors of their own, with the profile's range and with the fitted threshold.
        params = detector_parameters(profile.aruco)
        self._thorough = (params, cv2.aruco.ArucoDetector(dictionary, params))
        self._full_rate = profile.aruco.min_marker_perimeter_rate
        self._fast: tuple[cv2.aruco.DetectorParameters, cv2.aruco.ArucoDetector] | None = None
        if marker_px is not None:
            spec = profile.aruco
            size = 2 * round((marker_px / 4 - 1) / 2) + 1  # odd
            size = min(
                max(size, spec.adaptive_thresh_win_size_min), spec.adaptive_thresh_win_size_max
            )
            params = detector_parameters(spec)
            params.adaptiveThreshWinSizeMin = params.adaptiveThreshWinSizeMax = size
            self._fast = (params, cv2.aruco.ArucoDetector(dictionary, params))

    def detect(self, gray: np.ndarray) -> MarkerDetections:
        """Markers in the whole image, with the profile's whole range of thresholds."""
        corners, ids, _ = self._detector.detectMarkers(gray)
        return _pack(corners, ids)

    def detect_in(self, gray: np.ndarray, windows: Sequence[SearchWindow]) -> MarkerDetections:
        """Markers in ``windows`` only; corners are in full-image pixels.

        ``gray`` may also be a BGR frame: then only the windows are converted.
        """
        h, w = gray.shape[:2]
        all_ids: list[np.ndarray] = []
        all_corners: list[np.ndarray] = []
        for win in windows:
            crop = gray[win.y0 : win.y1, win.x0 : win.x1]
            if crop.size == 0:
                continue
            if crop.ndim == 3:
                crop = cv2.cvtColor(crop, cv2.COLOR_BGR2GRAY)
            # Same absolute minimum marker perimeter as in the full image.
            rate = min(self._full_rate * max(h, w) / max(crop.shape), 3.9)
            found = _search(*self._fast, crop, rate) if self._fast is not None else None
            if found is None or (
                win.marker_id not in found.ids if win.marker_id is not None else not len(found)
            ):
                found = _search(*self._thorough, crop, rate)
            if len(found):
                all_ids.append(found.ids)
                all_corners.append(found.corners_px + np.array([win.x0, win.y0], dtype=np.float64))
        if not all_ids:
            return _pack((), None)
        ids_cat = np.concatenate(all_ids)
        corners_cat = np.concatenate(all_corners)
        # Overlapping windows can report a marker twice: keep the first of each id.
        _, first = np.unique(ids_cat, return_index=True)
        return MarkerDetections(ids_cat[first], corners_cat[first])


def _search(
    params: cv2.aruco.DetectorParameters,
    detector: cv2.aruco.ArucoDetector,
    crop: np.ndarray,
    perimeter_rate: float,
) -> MarkerDetections:
    params.minMarkerPerimeterRate = perimeter_rate
    detector.setDetectorParameters(params)
    corners, ids, _ = detector.detectMarkers(crop)
    return _pack(corners, ids)


def _pack(corners: object, ids: np.ndarray | None) -> MarkerDetections:
    if ids is None or len(ids) == 0:
        return MarkerDetections(np.zeros(0, dtype=np.int64), np.zeros((0, 4, 2), dtype=np.float64))
    c = np.asarray(corners, dtype=np.float64).reshape(-1, 4, 2)
    return MarkerDetections(np.asarray(ids, dtype=np.int64).reshape(-1), c)
