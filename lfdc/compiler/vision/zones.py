"""Goal zones: static, so gathered over the whole video and reported with one pose each."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from lfdc.compiler.tracks import ObjectTrack
from lfdc.compiler.vision.objects import ObjectDetection


class ZoneAccumulator:
    """Goal zones are static: gather their detections over the video, report one pose each."""

    def __init__(self, join_m: float = 0.03) -> None:
        self.join_m = join_m
        self.groups: list[dict] = []

    def add(self, d: ObjectDetection) -> None:
        """One zone detection of one frame."""
        for g in self.groups:
            if g["colour"] == d.colour and math.hypot(d.x - g["x"], d.y - g["y"]) <= self.join_m:
                g["dets"].append(d)
                return
        self.groups.append({"colour": d.colour, "x": d.x, "y": d.y, "dets": [d]})

    def finish(
        self,
        n: int,
        first_id: int,
        frames_searched: int,
        min_fraction: float = 0.3,
    ) -> list[ObjectTrack]:
        """Zones seen in at least ``min_fraction`` of the frames searched, at their unhidden median pose."""
        out = []
        for g in self.groups:
            dets: list[ObjectDetection] = g["dets"]
            if len(dets) < max(min_fraction * frames_searched, 1):
                continue
            areas = np.array([d.area_m2 for d in dets])
            # Unhidden frames: a hand or a robot notches a zone, never swells it.
            good = [
                d for d, a in zip(dets, areas, strict=True) if a >= 0.97 * np.percentile(areas, 90)
            ]
            x = float(np.median([d.x for d in good]))
            y = float(np.median([d.y for d in good]))
            sym = Counter(d.symmetry_rad for d in good).most_common(1)[0][0]
            thetas = np.array([d.theta for d in good if math.isfinite(d.theta)])
            theta = math.nan
            if thetas.size and sym > 0:
                k = 2 * math.pi / sym
                theta = float(np.angle(np.mean(np.exp(1j * k * thetas))) / k)
            shape = Counter(d.shape for d in good).most_common(1)[0][0]
            size = tuple(np.median(np.array([d.size_m for d in good]), axis=0))
            if math.isfinite(theta) and abs(theta) > math.pi / 4:
                # Zones are painted square to the table: report theta in [-pi/4, pi/4) and
                # size_m as (extent along theta, across it), i.e. (x extent, y extent).
                theta -= math.copysign(math.pi / 2, theta)
                size = (size[1], size[0])
            ones = np.ones(n, dtype=bool)
            out.append(
                ObjectTrack(
                    first_id + len(out),
                    "zone",
                    g["colour"],
                    shape,
                    size,
                    sym,
                    np.full(n, x),
                    np.full(n, y),
                    np.full(n, theta),
                    ones,
                    np.zeros(n, dtype=bool),
                    ones,
                )
            )
        return out
