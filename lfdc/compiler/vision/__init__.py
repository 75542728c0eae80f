"""Vision tracking: overhead video -> robot and object tracks in table metres.

Entry point: :func:`track_video`. The camera setup comes from a
:class:`~lfdc.compiler.vision.profile.CameraProfile` (YAML); objects from its editable
colour/shape table; a learned segmenter can replace the colour detector through the
:class:`~lfdc.compiler.vision.objects.Detector` protocol.
"""

from lfdc.compiler.vision.objects import ColourShapeDetector, Detector, ObjectDetection
from lfdc.compiler.vision.pipeline import fit_table_homography, track_video
from lfdc.compiler.vision.profile import (
    CameraProfile,
    ObjectProfile,
    default_profile,
    load_camera_profile,
    load_object_profile,
)

__all__ = [
    "CameraProfile",
    "ColourShapeDetector",
    "Detector",
    "ObjectDetection",
    "ObjectProfile",
    "default_profile",
    "fit_table_homography",
    "load_camera_profile",
    "load_object_profile",
    "track_video",
]
