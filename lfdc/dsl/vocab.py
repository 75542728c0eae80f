"""Words shared by task files, scene files and the vision profiles.

Colours are names from a palette, not free RGB: the renderer paints them, the compiler's
colour profile recognises them, the task file refers to them. The palette here is the
built-in one; the compiler's profile table may add more names for real footage.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, StringConstraints

# name -> (B, G, R) as the renderer paints it (OpenCV order). Hues are spread so an HSV
# threshold separates them under uneven light.
PALETTE_BGR: dict[str, tuple[int, int, int]] = {
    "red": (40, 40, 210),
    "orange": (20, 130, 240),
    "yellow": (30, 210, 230),
    "green": (60, 170, 40),
    "cyan": (200, 190, 30),
    "blue": (200, 90, 20),
    "purple": (160, 40, 120),
    "magenta": (170, 40, 200),
}

ColourName = Annotated[str, StringConstraints(pattern=r"^[a-z][a-z0-9_]*$")]
Shape = Literal["box", "cylinder", "triangle"]
SizeClass = Literal["small", "medium", "large"]

# Largest footprint side (m) of each size class; the compiler and the scene generator
# both classify with these.
SIZE_CLASS_MAX_M: dict[str, float] = {"small": 0.05, "medium": 0.09, "large": 0.2}


def size_class_of(size_m: float) -> SizeClass:
    """The size class of an object whose largest footprint side is ``size_m`` metres."""
    for name, limit in SIZE_CLASS_MAX_M.items():
        if size_m <= limit:
            return name  # type: ignore[return-value]
    return "large"


class StrictModel(BaseModel):
    """Base of every file model: unknown keys are errors, values are validated on assignment.

    Numbers must be finite: a NaN or ``.inf`` length, time or pose means nothing physical.
    (Booleans standing in for numbers are refused when a file is read: ``lfdc.dsl.strict``.)
    """

    model_config = ConfigDict(
        extra="forbid", validate_assignment=True, frozen=False, allow_inf_nan=False
    )
