"""Headings: radians, counter-clockwise from +x, wrapped to (-pi, pi] everywhere in lfdc."""

from __future__ import annotations

import math
from typing import overload

import numpy as np


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: np.ndarray) -> np.ndarray: ...
def wrap_angle(angle: float | np.ndarray) -> float | np.ndarray:
    """Wrap radians to (-pi, pi]; a Python float stays a float (the physics loop's fast path)."""
    if isinstance(angle, float | int):
        w = math.fmod(angle + math.pi, 2 * math.pi)
        if w <= 0:
            w += 2 * math.pi
        return w - math.pi
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
