"""Marker search in windows: the single fitted threshold first, the profile's range after."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from lfdc.compiler.vision import default_profile
from lfdc.compiler.vision.aruco import MarkerDetector, SearchWindow
from lfdc.sim.scene import EffectsSpec
from lfdc.sim.scripted import HEAVY_EFFECTS, demo_scene


@pytest.fixture(scope="module", params=["clean", "heavy"])
def frames(request: pytest.FixtureRequest) -> list[np.ndarray]:
    effects = HEAVY_EFFECTS if request.param == "heavy" else EffectsSpec(tilt_px=6.0)
    scene = demo_scene(n_frames=12, n_robots=4, effects=effects)
    return list(scene.frames())[::3]


def _windows(found, half: int, shape: tuple[int, int]) -> list[SearchWindow]:
    h, w = shape
    out = []
    for mid, corners in found.as_dict().items():
        cx, cy = corners.mean(axis=0)
        x0, y0 = int(max(cx - half, 0)), int(max(cy - half, 0))
        out.append(SearchWindow(x0, y0, int(min(cx + half, w)), int(min(cy + half, h)), mid))
    return out


@pytest.mark.parametrize("marker_px", [20.0, 4.0])
def test_windows_find_every_marker_the_whole_image_shows(
    frames: list[np.ndarray], marker_px: float
) -> None:
    """20 px: the demo's markers, found by the quick pass; 4 px: a threshold window (3 px)
    that misses most of them, so the profile's range must find them again."""
    profile = default_profile()
    thorough = MarkerDetector(profile)
    windowed = MarkerDetector(profile, marker_px=marker_px)
    for frame in frames:
        whole = thorough.detect(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
        assert len(whole) >= 4
        found = windowed.detect_in(frame, _windows(whole, 30, frame.shape[:2]))
        assert sorted(found.ids.tolist()) == sorted(whole.ids.tolist())
        want = whole.as_dict()
        for mid, corners in found.as_dict().items():
            # Two thresholds' views of one noisy marker: the same corners to a pixel.
            assert np.abs(corners - want[mid]).max() < 1.0, f"marker {mid} corners moved"


def test_an_empty_window_finds_nothing(frames: list[np.ndarray]) -> None:
    detector = MarkerDetector(default_profile(), marker_px=20.0)
    assert len(detector.detect_in(frames[0], [SearchWindow(0, 0, 0, 0, 3)])) == 0
