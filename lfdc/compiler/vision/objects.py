"""Objects and goal zones by colour and shape: HSV thresholds, contours, templates.

The :class:`Detector` protocol is the seam for a learned segmenter (the paper uses Mask
R-CNN): anything that turns a frame and the pixel -> table map into
:class:`ObjectDetection` values can replace :class:`ColourShapeDetector`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal, Protocol

import cv2
import numpy as np

from lfdc.compiler.vision.homography import apply_homography, map_point, metres_per_pixel
from lfdc.compiler.vision.profile import DetectionSpec, HsvRange, ObjectProfile

Kind = Literal["object", "zone"]

# Rotational symmetry of each template's footprint, radians (circle: heading undefined).
SYMMETRY_RAD = {"rectangle": math.pi, "square": math.pi / 2, "triangle": 2 * math.pi / 3}


@dataclass(frozen=True)
class ObjectDetection:
    """One object or zone seen in one frame, in table metres.

    ``theta`` is the footprint's orientation folded into its symmetry (NaN for circles);
    ``symmetry_rad`` says by how much it is ambiguous; ``heading`` resolves it when the
    object carries a mark (a hole in its colour mask, off centre). ``fill`` is contour area over the
    template's area: a low value means the object is partly hidden.
    """

    colour: str
    shape: str
    kind: Kind
    x: float
    y: float
    theta: float
    symmetry_rad: float
    size_m: tuple[float, float]
    area_m2: float
    fill: float
    centre_px: tuple[float, float]
    # Absolute heading from a mark on the object (the simulator's white dot towards +theta),
    # NaN when none is seen.
    heading: float = math.nan


class Detector(Protocol):
    """Finds objects and zones in one BGR frame."""

    def detect(
        self, frame_bgr: np.ndarray, pixel_to_table: np.ndarray, *, with_zones: bool = True
    ) -> list[ObjectDetection]:
        """All objects (and, if ``with_zones``, goal zones) in the frame, in table metres."""
        ...


def _mask(
    hsv: np.ndarray, hue: list[tuple[int, int]], sat: tuple[int, int], val: tuple[int, int]
) -> np.ndarray:
    out: np.ndarray | None = None
    for lo, hi in hue:
        m = cv2.inRange(hsv, (lo, sat[0], val[0]), (hi, sat[1], val[1]))
        out = m if out is None else cv2.bitwise_or(out, m)
    assert out is not None  # HsvRange guarantees at least one interval
    return out


def _fold(angle: float, period: float) -> float:
    """``angle`` folded into [-period/2, period/2)."""
    return (angle + period / 2) % period - period / 2


@dataclass(frozen=True)
class _Outline:
    """One outline measured in table metres and matched to a shape template."""

    centre: tuple[float, float]
    area_m2: float  # of the polygon through boundary pixel centres
    sides_m: tuple[float, float]  # long, short: its bounding rectangle, padded a pixel
    perimeter_m: float
    moments: dict[str, float]
    shape: str
    fill: float
    theta: float
    symmetry: float


class ColourShapeDetector:
    """HSV thresholds per colour of the profile table, contours, best-fitting shape template.

    Works on a ``downscale``-times smaller image (the masks only need the outline; centres
    come from contour moments, which average the quantisation away).
    """

    def __init__(
        self, table: ObjectProfile, downscale: int = 2, spec: DetectionSpec | None = None
    ) -> None:
        self.table = table
        self.downscale = int(downscale)
        self.spec = spec = spec or DetectionSpec()
        self._kernel = np.ones((3, 3), np.uint8)
        self._template_shape: dict[str, str] = {}
        for name, shape in table.shapes.items():
            self._template_shape.setdefault(shape.template, name)
        self._min_fill = {s.template: s.min_fill for s in table.shapes.values()}
        # Hue -> colour membership, to see which colours a blob holds with one product.
        member = np.zeros((180, len(table.colours)), np.int64)
        for ci, rng in enumerate(table.colours.values()):
            for lo, hi in rng.hue:
                member[lo : hi + 1, ci] = 1
        self._hue_member = member
        lows = [(r.sat[0], r.val[0]) for r in table.colours.values()]
        self._obj_lo = (0, min(s for s, _ in lows), min(v for _, v in lows))
        self._min_blob_px = spec.min_blob_px
        self._h_key: np.ndarray | None = None
        self._inv = np.eye(3)
        self._small_to_table = np.eye(3)
        self._mpp = 1.0

    def detect(
        self, frame_bgr: np.ndarray, pixel_to_table: np.ndarray, *, with_zones: bool = True
    ) -> list[ObjectDetection]:
        """All objects (and, if ``with_zones``, the goal zones) in the frame.

        Objects: one threshold at object saturation finds every coloured blob; the
        per-colour thresholds then run only inside blobs whose hues hold that colour (most
        of a table is grey). Zones are pale and static, so the caller asks for them on a
        few frames only; they get whole-image per-colour thresholds.
        """
        ds = self.downscale
        small = (
            frame_bgr
            if ds == 1
            else cv2.resize(frame_bgr, None, fx=1 / ds, fy=1 / ds, interpolation=cv2.INTER_LINEAR)
        )
        hsv = cv2.cvtColor(small, cv2.COLOR_BGR2HSV)
        if self._h_key is None or not np.array_equal(self._h_key, pixel_to_table):
            self._h_key = pixel_to_table.copy()
            self._inv = np.linalg.inv(pixel_to_table)
            # Working-scale pixel centres are at (x + 0.5) * ds - 0.5 in full-scale pixels.
            shift = 0.5 * ds - 0.5
            scale = np.array([[ds, 0.0, shift], [0.0, ds, shift], [0.0, 0.0, 1.0]])
            self._small_to_table = pixel_to_table @ scale
            fh, fw = frame_bgr.shape[:2]
            self._mpp = metres_per_pixel(pixel_to_table, (fw / 2, fh / 2))
            # Pixels (at the working scale) of the smallest object, less some slack.
            spec = self.spec
            smallest_px = (self.table.min_side_m / (ds * self._mpp)) ** 2
            self._min_blob_px = max(spec.min_blob_px, int(spec.min_blob_share * smallest_px))
        # The opening also erases thin saturated lines (a zone's painted border).
        coloured = cv2.morphologyEx(
            cv2.inRange(hsv, self._obj_lo, (179, 255, 255)), cv2.MORPH_OPEN, self._kernel
        )
        # CCOMP: every component's outer boundary is top level, even inside another's hole.
        blobs, hier = cv2.findContours(coloured, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE)
        out: list[ObjectDetection] = []
        names = list(self.table.colours)
        hh, ww = hsv.shape[:2]
        for bi, blob in enumerate(blobs):
            if hier[0, bi, 3] != -1:
                continue
            x, y, w, h = cv2.boundingRect(blob)
            if (
                w * h < self._min_blob_px
                or min(w, h) * ds * self._mpp * self.spec.blob_side_slack < self.table.min_side_m
            ):
                continue
            x0, y0, x1, y1 = max(x - 1, 0), max(y - 1, 0), min(x + w + 1, ww), min(y + h + 1, hh)
            sub = hsv[y0:y1, x0:x1]
            hist = np.bincount(sub[..., 0][coloured[y0:y1, x0:x1] > 0], minlength=180)[:180]
            present = hist @ self._hue_member
            for ci in np.flatnonzero(present >= self._min_blob_px):
                colour = names[ci]
                rng = self.table.colours[colour]
                obj = cv2.morphologyEx(
                    _mask(sub, rng.hue, rng.sat, rng.val), cv2.MORPH_OPEN, self._kernel
                )
                out.extend(self._from_mask(obj, colour, "object", pixel_to_table, (x0, y0), small))
        if with_zones:
            zr = self.table.zones
            for colour, rng in self.table.colours.items():
                # The opening cuts off the blur halo outside a zone's painted outline, which
                # reads as pale paint too and leaks in wherever noise breaks the outline.
                zone = cv2.morphologyEx(
                    _mask(hsv, rng.hue, zr.sat, zr.val), cv2.MORPH_OPEN, self._kernel
                )
                for d in self._from_mask(zone, colour, "zone", pixel_to_table, (0, 0)):
                    out.append(self._outlined(d, hsv, rng))
        return _dedupe(out, self.spec.duplicate_px)

    def _table_points(self, points: np.ndarray) -> np.ndarray:
        """Working-scale pixel points (any ``(..., 2)`` shape) in table metres."""
        return apply_homography(self._small_to_table, points)

    def _outlined(self, d: ObjectDetection, hsv: np.ndarray, rng: HsvRange) -> ObjectDetection:
        """The zone ``d`` sized to the outer edge of its painted outline, when one is seen,
        else to its pale fill plus the profile's ``border_m`` each side."""
        zr, spec = self.table.zones, self.spec
        pale = (d.size_m[0] + 2 * zr.border_m, d.size_m[1] + 2 * zr.border_m)
        fallback = replace(d, size_m=pale)
        if zr.outline_sat_min is None:
            return fallback
        ds, mpp = self.downscale, self._mpp
        reach = int((max(d.size_m) / 2 + 2 * zr.border_m + spec.outline_search_m) / (ds * mpp)) + 2
        cx, cy = (round((c + 0.5) / ds - 0.5) for c in d.centre_px)
        x0, y0 = max(cx - reach, 0), max(cy - reach, 0)
        sub = hsv[y0 : cy + reach + 1, x0 : cx + reach + 1]
        # Every outline pixel, not a contour: noise breaks a thin outline here and there.
        ring = np.argwhere(_mask(sub, rng.hue, (zr.outline_sat_min, 255), zr.val) > 0)
        if len(ring) < spec.outline_min_px:
            return fallback
        tab = self._table_points(ring[:, ::-1] + (x0, y0))
        (_, _), (rw, rh), _ = cv2.minAreaRect(tab.astype(np.float32))
        # Outermost pixel centres lie half a (downscaled) pixel inside the edge; an edge pixel
        # partly painted reads as outline the more, the more the camera blurs: half a pixel
        # all told, within 1.5 mm of the simulator's zones with a sharp camera or a blurred one.
        pad = 0.5 * ds * mpp
        outer = (max(rw, rh) + pad, min(rw, rh) + pad)
        limit = 2 * zr.border_m + spec.outline_tolerance_m
        if not all(abs(o - p) <= limit for o, p in zip(outer, pale, strict=True)):
            return fallback  # not this zone's outline alone (an object of its colour on it)
        return replace(d, size_m=(float(outer[0]), float(outer[1])))

    def _from_mask(
        self,
        mask: np.ndarray,
        colour: str,
        kind: Kind,
        h: np.ndarray,
        offset: tuple[int, int],
        image_bgr: np.ndarray | None = None,
    ) -> list[ObjectDetection]:
        ds = self.downscale
        # CCOMP, not EXTERNAL: a zone whose hue matches the table's frame (orange on a
        # brown frame) lies inside the frame's ring, and is an outer boundary all the same.
        contours, hier = cv2.findContours(
            mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_SIMPLE, offset=offset
        )
        min_side = self.table.zones.min_side_m if kind == "zone" else self.table.min_side_m
        # Contour points lie on boundary pixel centres: half a (small) pixel inside the edge.
        found: list[ObjectDetection] = []
        for ci, c in enumerate(contours):
            if len(c) < 3 or hier[0, ci, 3] != -1:
                continue
            x, y, w, hh = cv2.boundingRect(c)
            # A rotated rectangle's short side is no longer than its bounding box's.
            if (
                max(w, hh) * ds < self.spec.min_contour_px
                or (min(w, hh) + 1) * ds * self._mpp * self.spec.blob_side_slack < min_side
            ):
                continue
            if kind == "zone":
                ox, oy = offset
                filled = cv2.countNonZero(mask[y - oy : y - oy + hh, x - ox : x - ox + w])
                if filled / max(cv2.contourArea(c), 1.0) < self.table.zones.min_fill:
                    continue
            seen = self._outline(c, kind)
            if seen is None:
                continue
            side_long, side_short = seen.sides_m
            if side_short < min_side or side_long > self.table.max_side_m * (
                self.spec.zone_max_side_ratio if kind == "zone" else 1.0
            ):
                continue
            if kind == "zone" and seen.fill < self.spec.zone_min_rect_fill:
                # A piece of the table's frame (fill ~0.2), not a painted zone: a zone stays
                # a plain shape even with objects and robots notching it.
                continue
            blend = None
            if kind == "object" and image_bgr is not None:
                blend = _Blend.around(image_bgr, c)
            outline = c
            if seen.shape == "unknown" and blend is not None:
                # The colour threshold rounded a small shape's corners off (a triangle's
                # fill drops below its template's): its half-coverage outline judges it.
                refined = blend.outline()
                second = self._outline(refined, kind) if refined is not None else None
                if second is not None and second.shape != "unknown":
                    seen, outline = second, refined
            shape, fill, theta, sym = seen.shape, seen.fill, seen.theta, seen.symmetry
            if blend is not None and sym in (SYMMETRY_RAD["square"], SYMMETRY_RAD["rectangle"]):
                theta = blend.edge_angle(h, self._inv, ds, seen.centre, theta, sym)
            (cx, cy), area = seen.centre, seen.area_m2
            if kind == "object":
                if blend is not None:  # m2 per px2: the same outline in table metres and pixels
                    cover = blend.moments()
                    true_area = cover["m00"] * area / max(cv2.contourArea(outline), 1e-9)
                    aspect = _aspect(cover)
                else:  # too little contrast to find the edge: a fixed correction
                    inset = ds * self._mpp / 2 - self.table.edge_dilation_px * self._mpp
                    true_area = area + seen.perimeter_m * inset + math.pi * inset**2
                    aspect = _aspect(seen.moments)
                side_long, side_short = _sides_from_area(shape, true_area, aspect)
            heading = math.nan
            if kind == "object" and hier[0, ci, 2] != -1:
                heading = self._mark_heading(contours, hier, ci, (cx, cy), side_long)
            cpx = map_point(self._inv, cx, cy)
            found.append(
                ObjectDetection(
                    colour=colour,
                    shape=shape,
                    kind=kind,
                    x=float(cx),
                    y=float(cy),
                    theta=theta,
                    symmetry_rad=sym,
                    size_m=(float(side_long), float(side_short)),
                    area_m2=area,
                    fill=fill,
                    centre_px=cpx,
                    heading=heading,
                )
            )
        return found

    def _outline(self, contour: np.ndarray, kind: Kind) -> _Outline | None:
        """Place, size and classify one outline (pixel-centre contour points, working scale)."""
        ds = self.downscale
        tab = self._table_points(contour).astype(np.float32)
        m = cv2.moments(tab)
        if m["m00"] <= 0:
            return None
        (rcx, rcy), (rw, rh), rang = cv2.minAreaRect(tab)
        # One small pixel of outline lost on each side (boundary pixel centres).
        pad = ds * self._mpp
        sides = (max(rw, rh) + pad, min(rw, rh) + pad)
        area = float(m["m00"])
        centre = (m["m10"] / m["m00"], m["m01"] / m["m00"])
        if kind == "zone":
            # Objects sitting on a zone's edge notch its outline; the bounding
            # rectangle keeps the zone's true extent where moments would shift.
            centre = (float(rcx), float(rcy))
        shape, fill, theta, sym = self._classify(tab, area, (rw, rh), rang, centre)
        return _Outline(
            centre, area, sides, float(cv2.arcLength(tab, True)), m, shape, fill, theta, sym
        )

    def _mark_heading(
        self,
        contours: tuple[np.ndarray, ...],
        hier: np.ndarray,
        ci: int,
        centre: tuple[float, float],
        side_m: float,
    ) -> float:
        """Heading from the centre to a small off-centre hole (a painted mark), or NaN."""
        outer = max(cv2.contourArea(contours[ci]), 1.0)
        lo, hi = self.spec.mark_area_range
        best, best_area = None, 0.0
        k = hier[0, ci, 2]
        while k != -1:
            a = cv2.contourArea(contours[k])
            if lo * outer <= a <= hi * outer and a > best_area:
                best, best_area = contours[k], a
            k = hier[0, k, 0]
        if best is None:
            return math.nan
        hole = self._table_points(best.reshape(-1, 2)).mean(axis=0)
        dx, dy = hole[0] - centre[0], hole[1] - centre[1]
        if math.hypot(dx, dy) < self.spec.mark_min_offset * side_m:
            return math.nan
        return math.atan2(dy, dx)

    def _classify(
        self,
        tab: np.ndarray,
        area: float,
        rect_wh: tuple[float, float],
        rect_angle_deg: float,
        centre: tuple[float, float],
    ) -> tuple[str, float, float, float]:
        """Best template by fill ratio -> (shape name, fill, theta, symmetry)."""
        rw, rh = rect_wh
        fills: dict[str, float] = {}
        if "rectangle" in self._template_shape:
            fills["rectangle"] = area / max(rw * rh, 1e-12)
        if "circle" in self._template_shape:
            # Not the enclosing circle: a stub of a same-coloured line (the painted outline
            # of the zone an object rests on) would inflate it and make a cylinder a box.
            d = tab.reshape(-1, 2) - np.array(centre)
            dist2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
            # The percentile without np.percentile's cost.
            k = (self.spec.circle_radius_percentile * (len(dist2) - 1)) // 100
            r = math.sqrt(float(np.partition(dist2, k)[k]))
            fills["circle"] = min(area / max(math.pi * r * r, 1e-12), 1.0)
        tri = None
        # A triangle fills at most ~0.6 of its circle or rectangle, and a shape filling
        # either better fills its enclosing triangle less: no triangle to look for then.
        if (
            "triangle" in self._template_shape
            and max(fills.values(), default=0.0) < self.spec.triangle_below_fill
        ):
            try:
                tri_area, tri = cv2.minEnclosingTriangle(cv2.convexHull(tab.reshape(-1, 1, 2)))
                fills["triangle"] = area / max(float(tri_area), 1e-12)
            except cv2.error:  # degenerate hulls (collinear points) have no triangle
                fills["triangle"] = 0.0
        best = max(fills, key=lambda k: fills[k])
        fill = fills[best]
        if fill < self._min_fill[best]:
            return "unknown", fill, math.nan, 0.0
        shape = self._template_shape[best]
        if best == "circle":
            return shape, fill, math.nan, 0.0
        if best == "triangle" and tri is not None:
            v = tri.reshape(-1, 2)
            # Direction from the centre to the vertex farthest from it (a corner of the triangle).
            d = v - np.asarray(centre)
            k = int(np.argmax(np.hypot(d[:, 0], d[:, 1])))
            sym = SYMMETRY_RAD["triangle"]
            return shape, fill, _fold(math.atan2(d[k, 1], d[k, 0]), sym), sym
        long_is_w = rw >= rh
        ang = math.radians(rect_angle_deg) + (0.0 if long_is_w else math.pi / 2)
        square = is_square(rw, rh, self.spec.square_tolerance)
        sym = SYMMETRY_RAD["square" if square else "rectangle"]
        return shape, fill, _fold(ang, sym), sym


def is_square(a: float, b: float, tolerance: float) -> bool:
    """Whether a rectangle with these sides is taken for a square: a quarter turn maps it
    onto itself, and the difference of its measured sides (under ``tolerance`` of the
    longer) is noise."""
    return abs(a - b) < tolerance * max(a, b)


def _sides_from_area(shape: str, area_m2: float, aspect: float) -> tuple[float, float]:
    """Footprint sides from its true area (and a box's ratio of sides)."""
    if shape == "cylinder":
        d = 2.0 * math.sqrt(area_m2 / math.pi)
        return d, d
    if shape == "triangle":
        side = math.sqrt(4.0 * area_m2 / math.sqrt(3.0))
        return side, side
    return math.sqrt(area_m2 * aspect), math.sqrt(area_m2 / aspect)


def _aspect(moments: dict[str, float]) -> float:
    """Long over short side of a rectangle with these second moments (they go as
    side**3 * other side). A bounding rectangle snaps to whole pixels instead: a square
    12 px across reads 13 x 12."""
    mu20, mu02, mu11 = moments["mu20"], moments["mu02"], moments["mu11"]
    spread = math.hypot(mu20 - mu02, 2.0 * mu11)
    major, minor = mu20 + mu02 + spread, mu20 + mu02 - spread
    return math.sqrt(major / minor) if minor > 0 else 1.0


# Below this colour contrast (BGR units, grey removed) an edge's half level is lost in noise.
MIN_EDGE_CONTRAST = 30.0
# An edge-angle vote this coherent (1: every edge pixel agrees) and this close to the
# outline's angle (whose error reaches 6 degrees) refines it.
_EDGE_COHERENCE = 0.75
_EDGE_ANGLE_AGREE_RAD = math.radians(6.0)
_KERNEL = np.ones((3, 3), np.uint8)


class _Blend:
    """How far each pixel around a blob is from the table's colour towards the object's.

    A colour threshold cuts a blurred edge wherever the blend leaves the colour's range:
    up to a pixel inside for dim colours on a light table (a purple cylinder filmed 2 mm
    small), and it rounds a small triangle's corners off. Blur and anti-aliasing blend the
    object's colour linearly with the table's, so the blend fraction ``alpha`` says how
    much of each pixel the object covers, for any colour, table and lighting. Object and
    table colours are the means just inside and just outside the threshold outline (a
    robot's dark body beside it has no colour either); alpha is read up to two pixels
    around that outline.
    """

    def __init__(
        self,
        alpha: np.ndarray,
        inside: np.ndarray,
        core: np.ndarray,
        near: np.ndarray,
        corner: tuple[int, int],
    ) -> None:
        self.alpha, self.corner = alpha, corner
        self.inside, self.core, self.near = inside, core, near  # masks: outline, -1 px, +2 px

    @classmethod
    def around(cls, image_bgr: np.ndarray, contour: np.ndarray) -> _Blend | None:
        """The blend around ``contour`` (working-scale pixels); None when the object's and
        the table's colours are too close to tell apart."""
        x, y, w, h = cv2.boundingRect(contour)
        hh, ww = image_bgr.shape[:2]
        x0, y0, x1, y1 = max(x - 4, 0), max(y - 4, 0), min(x + w + 4, ww), min(y + h + 4, hh)
        inside = np.zeros((y1 - y0, x1 - x0), np.uint8)
        cv2.drawContours(inside, [contour], 0, 1, -1, offset=(-x0, -y0))
        core = cv2.erode(inside, _KERNEL)
        near = cv2.dilate(inside, _KERNEL, iterations=2)
        ring = cv2.dilate(near, _KERNEL, iterations=2) - near
        if cv2.countNonZero(core) < 4 or cv2.countNonZero(ring) < 4:
            return None
        window = image_bgr[y0:y1, x0:x1]
        obj, bg = cv2.mean(window, core)[:3], cv2.mean(window, ring)[:3]
        # Chroma: colour less its grey part, which shadows, white marks and robots' dark
        # bodies are made of. It is linear in the blend; span sums to zero, so
        # alpha = chroma(p - bg) . span / |span|^2 = (p - bg) . span / |span|^2.
        diff = [o - b for o, b in zip(obj, bg, strict=True)]
        grey = sum(diff) / 3.0
        span = [d - grey for d in diff]
        contrast2 = sum(v * v for v in span)
        if contrast2 < MIN_EDGE_CONTRAST**2:
            return None
        weights = np.array([span], np.float32) / contrast2
        offset = sum(b * w for b, w in zip(bg, weights[0], strict=True))
        alpha = cv2.transform(window.astype(np.float32), weights) - offset
        return cls(alpha.reshape(window.shape[:2]), inside, core > 0, near > 0, (x0, y0))

    def moments(self) -> dict[str, float]:
        """Moments of the object's coverage: 1 inside the threshold outline (a painted mark
        included), alpha in the two pixels around its edge. Unclipped, noise averages out."""
        zero, one = np.float32(0.0), np.float32(1.0)
        return cv2.moments(np.where(self.core, one, np.where(self.near, self.alpha, zero)))

    def edge_angle(
        self,
        h: np.ndarray,
        to_px: np.ndarray,
        downscale: int,
        centre_m: tuple[float, float],
        outline_theta: float,
        symmetry: float,
    ) -> float:
        """A box's angle (table radians, folded into ``symmetry``; ``h`` maps full-scale
        pixels to the table, ``to_px`` back) from the gradient of its coverage along its
        edges: every edge pixel votes, to a fraction of a pixel, where the outline's
        bounding rectangle snaps to the working-scale grid (2.3-2.7 degrees RMS on a still
        5 cm box, a corner a millimetre off). Edge normals point a quarter turn apart, so
        four times their angle agrees (Scharr's gradient: Sobel's bends directions by up to
        a degree). A rectangle takes the quarter turn of its long side, ``outline_theta``.
        Without clear edges, or with edges of something else in the band (the painted
        outline of the zone it stands in), the outline's angle stands."""
        gx = cv2.Scharr(self.alpha, cv2.CV_32F, 1, 0)
        gy = cv2.Scharr(self.alpha, cv2.CV_32F, 0, 1)
        band = self.near & ~self.core
        x, y = gx[band].astype(np.float64), gy[band].astype(np.float64)
        # g**4 / |g|**2 for g = x + iy, in real arithmetic.
        power = x * x + y * y
        c2, s2 = x * x - y * y, 2.0 * x * y
        weight = 1.0 / np.maximum(power, 1e-12)
        vote_c, vote_s = (
            float(np.dot(c2 * c2 - s2 * s2, weight)),
            float(np.dot(2.0 * c2 * s2, weight)),
        )
        if math.hypot(vote_c, vote_s) < _EDGE_COHERENCE * float(power.sum()):
            return outline_theta
        normal = math.atan2(vote_s, vote_c) / 4.0
        # An edge's direction, through the homography at the centre, in table metres.
        u, v = map_point(to_px, *centre_m)
        x0, y0 = map_point(h, u, v)
        x1, y1 = map_point(
            h,
            u + downscale * math.cos(normal + math.pi / 2),
            v + downscale * math.sin(normal + math.pi / 2),
        )
        quarter = math.pi / 2
        angle = _fold(math.atan2(y1 - y0, x1 - x0), quarter)
        if symmetry > quarter:
            angle += quarter * round(_fold(outline_theta - angle, symmetry) / quarter)
        if abs(_fold(angle - outline_theta, quarter)) > _EDGE_ANGLE_AGREE_RAD:
            return outline_theta
        return _fold(angle, symmetry)

    def outline(self) -> np.ndarray | None:
        """The outline at half coverage (working-scale pixel-centre points), or None."""
        reach = cv2.dilate(self.inside, _KERNEL) > 0
        body = (reach & (self.alpha > 0.5)).astype(np.uint8)
        outlines, _ = cv2.findContours(body, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        if not outlines:
            return None
        best = max(outlines, key=cv2.contourArea)
        if cv2.contourArea(best) < 4:
            return None
        return best + np.array(self.corner, dtype=best.dtype)


def _dedupe(dets: list[ObjectDetection], within_px: float) -> list[ObjectDetection]:
    """Blobs with overlapping boxes see each other's pixels: keep one of each repeat."""
    out: list[ObjectDetection] = []
    for d in sorted(dets, key=lambda d: -d.area_m2):
        if not any(
            o.colour == d.colour
            and o.kind == d.kind
            and abs(o.centre_px[0] - d.centre_px[0]) < within_px
            and abs(o.centre_px[1] - d.centre_px[1]) < within_px
            for o in out
        ):
            out.append(d)
    return out


def colour_of_bgr(bgr: tuple[int, int, int], table: ObjectProfile) -> str | None:
    """The table colour an unlit BGR paint falls into (used to check the profile table)."""
    hsv = cv2.cvtColor(np.uint8([[bgr]]), cv2.COLOR_BGR2HSV)[0, 0]
    for name, rng in table.colours.items():
        if _in_range(hsv, rng):
            return name
    return None


def _in_range(hsv: np.ndarray, rng: HsvRange) -> bool:
    h, s, v = (int(t) for t in hsv)
    return (
        any(lo <= h <= hi for lo, hi in rng.hue)
        and rng.sat[0] <= s <= rng.sat[1]
        and rng.val[0] <= v <= rng.val[1]
    )
