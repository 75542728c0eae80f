"""C(I) on a demo's own frames: the demos' rewards read the goal classifier as the env's do.

With ``--reward full`` or ``classifier`` every env step's reward has w1*C(I) of the frame
the camera renders; the demos' transitions in the replay buffer get the same term from the
demo video's frames (decoded once, cropped through the compiler's fitted homography, in
the view the classifier was trained on: the zone, or the box's pose at the segment start).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np

from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.goal_view import table_to_pixel_from_tracks
from lfdc.skills_lib.learned.observation import ContactGoal


def demo_probabilities(
    video: Path,
    tracks: Any,
    classifier: Any,
    goal: ContactGoal,
    start_pose: np.ndarray,
    frames: list[int],
) -> dict[int, float]:
    """Frame index -> C(I) of that frame of ``video``, for each of ``frames``."""
    if goal.goal_theta is None:
        centre, heading = goal.goal_xy, 0.0
    else:
        centre, heading = (float(start_pose[0]), float(start_pose[1])), float(start_pose[2])
    view = classifier.view(
        (float(centre[0]), float(centre[1])), float(math.remainder(heading, 2 * math.pi))
    )
    table_to_pixel = table_to_pixel_from_tracks(tracks.homography)
    wanted = set(frames)
    out: dict[int, float] = {}
    cap = cv2.VideoCapture(str(video))
    try:
        k = 0
        while len(out) < len(wanted):
            ok, frame = cap.read()
            if not ok:
                break
            if k in wanted:
                out[k] = float(classifier.goal_probability(frame, table_to_pixel, view))
            k += 1
    finally:
        cap.release()
    if len(out) < len(wanted):
        raise LfdcError(f"{video}: the video ended at frame {k}, before frame {max(wanted)}")
    return out


def load_classifier(folder: Path | None) -> tuple[Any, str]:
    """The goal classifier saved in ``folder`` (None: none) and a short id of its weights."""
    if folder is None:
        return None, "none"
    from lfdc.skills_lib.learned.classifier_reward import _classifier_modules
    from lfdc.skills_lib.manifest import sha256_file

    goal_classifier, _ = _classifier_modules()
    clf = goal_classifier.load(folder)
    return clf, sha256_file(folder / "classifier.pt")[:12]


__all__ = ["demo_probabilities", "load_classifier"]
