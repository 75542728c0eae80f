"""Third-party camera footage: the marker detector on pixels nobody here rendered."""

from __future__ import annotations

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest

from lfdc.compiler.vision.aruco import MarkerDetector
from lfdc.compiler.vision.profile import ArucoSpec, CameraProfile, default_profile
from lfdc.compiler.vision.video import VideoReader

REAL = Path(__file__).resolve().parents[2].parent / "shared" / "realdata" / "aruco"
# CI always has shared/ beside the checkout: there a missing folder is a failure, not a skip.
IN_CI = bool(os.environ.get("CI"))
pytestmark = pytest.mark.skipif(
    not REAL.is_dir() and not IN_CI, reason=f"shared real ArUco data not found at {REAL}"
)


def test_real_footage_is_present() -> None:
    assert REAL.is_dir(), f"real ArUco footage missing at {REAL}"
    assert len(json.loads((REAL / "ground_truth_opencv.json").read_text())) > 0


def _profile(dictionary: str, refinement: str) -> CameraProfile:
    """A camera profile for another lab's setup: only the dictionary and tuning change."""
    p = default_profile().model_copy(deep=True)
    p.aruco = ArucoSpec(dictionary=dictionary, corner_refinement=refinement)
    p.base_dir = str(REAL)
    return p


def _truth() -> dict:
    return json.loads((REAL / "ground_truth_opencv.json").read_text()) if REAL.is_dir() else {}


@pytest.mark.parametrize("name", sorted(_truth()))
def test_every_ground_truth_marker_found_within_tolerance(name: str) -> None:
    entry = _truth()[name]
    # The reference corners are OpenCV's own unrefined regression values (whole pixels).
    found = MarkerDetector(_profile(entry["dictionary"], "none")).detect(
        cv2.imread(str(REAL / name), cv2.IMREAD_GRAYSCALE)
    )
    by_id = found.as_dict()
    tol = float(entry["corner_tolerance_px"])
    for marker in entry["markers"]:
        assert marker["id"] in by_id, f"{name}: marker {marker['id']} not found"
        err = np.abs(by_id[marker["id"]] - np.asarray(marker["corners"])).max()
        assert err <= tol + 1e-6, f"{name}: marker {marker['id']} corners off by {err:.2f} px"


@pytest.mark.parametrize("name", ["img_00.jpg", "img_02.jpg", "img_03.jpg"])
def test_unlabelled_images_show_their_17_markers(name: str) -> None:
    found = MarkerDetector(_profile("DICT_6X6_250", "subpix")).detect(
        cv2.imread(str(REAL / name), cv2.IMREAD_GRAYSCALE)
    )
    assert len(set(found.ids.tolist())) >= 17


@pytest.mark.parametrize("name", ["output.avi", "multipattern.avi"])
def test_id0_in_every_video_frame(name: str) -> None:
    detector = MarkerDetector(_profile("DICT_4X4_50", "subpix"))
    with VideoReader(REAL / name) as reader:
        seen = [
            0 in detector.detect(cv2.cvtColor(f, cv2.COLOR_BGR2GRAY)).ids for f in reader.frames()
        ]
    assert len(seen) == 10 and all(seen), (
        f"{name}: id 0 missing in frames {[i for i, s in enumerate(seen) if not s]}"
    )
