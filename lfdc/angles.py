"""Headings: radians, counter-clockwise from +x, wrapped to (-pi, pi] everywhere in lfdc."""

from __future__ import annotations

import math
from typing import overload

import numpy as np


@overload
def wrap_angle(angle: float, *, shift_first: bool = False) -> float: ...
@overload
def wrap_angle(angle: np.ndarray, *, shift_first: bool = False) -> np.ndarray: ...
def wrap_angle(angle: float | np.ndarray, *, shift_first: bool = False) -> float | np.ndarray:
    """Wrap radians to (-pi, pi]; a Python float stays a float (the physics loop's fast path).

    ``shift_first``: compute ``(a + pi) mod 2 pi - pi`` (``-pi`` read as ``pi``), the
    arithmetic the tracker's saved tracks were made with; same range, but the last bit
    differs from the default's for about one angle in four, so tracks keep it.
    """
    if shift_first:
        shifted = np.mod(np.asarray(angle, dtype=np.float64) + math.pi, 2 * math.pi) - math.pi
        return np.where(shifted == -math.pi, math.pi, shifted)
    if isinstance(angle, float | int):
        w = math.fmod(angle + math.pi, 2 * math.pi)
        if w <= 0:
            w += 2 * math.pi
        return w - math.pi
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)
    return float(wrapped) if np.ndim(wrapped) == 0 else wrapped
