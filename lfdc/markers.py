"""ArUco marker dictionaries: the one lookup the simulator's camera and the tracker share."""

from __future__ import annotations

from pathlib import Path

import cv2

from lfdc.errors import VisionError


def aruco_dictionary(name: str, base_dir: str | Path | None = None) -> cv2.aruco.Dictionary:
    """An OpenCV predefined dictionary by name (``DICT_4X4_50``), or a custom one from a
    ``.yml`` file that ``cv2.aruco.Dictionary.readDictionary`` reads (relative paths
    against ``base_dir``); an unknown name or a bad file raises VisionError."""
    if name.startswith("DICT_"):
        code = getattr(cv2.aruco, name, None)
        if not isinstance(code, int):
            raise VisionError(f"unknown ArUco dictionary '{name}' (expected e.g. DICT_4X4_50)")
        return cv2.aruco.getPredefinedDictionary(code)
    path = Path(name)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.is_file():
        raise VisionError(f"{path}: ArUco dictionary file not found")
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    dictionary = cv2.aruco.Dictionary()
    ok = fs.isOpened() and dictionary.readDictionary(fs.root())
    fs.release()
    if not ok:
        raise VisionError(f"{path}: not an ArUco dictionary file (nmarkers, markersize, marker_i)")
    return dictionary
