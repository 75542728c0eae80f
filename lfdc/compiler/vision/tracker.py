"""Identities across frames: robots by marker id, objects by assignment plus a Kalman filter.

Robots carry their identity (the marker id), so their tracker only gates out impossible
jumps (a misread id) and predicts where to look next. Objects of one colour look alike, so
each frame's detections are assigned to the predicted tracks with the Hungarian method
(``scipy.optimize.linear_sum_assignment``) on table distance, gated; a track survives
missed frames on its prediction, and tracks of one colour that see an object by turns
(never both whole in one frame, handing over where it was) are joined afterwards. Short
dropouts are bridged by interpolation (the video is offline), and so are dropouts of any
length that an occluder (a hand, see :mod:`~lfdc.compiler.vision.occluders`) explains: a
hidden object has not left.
"""

from __future__ import annotations

import math
import statistics
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from lfdc.angles import wrap_angle
from lfdc.compiler.tracks import ObjectTrack, RobotTrack, lead_in_frames
from lfdc.compiler.vision.aruco import SearchWindow
from lfdc.compiler.vision.filters import (
    ConstantVelocityKalman,
    bridge_gaps,
    smooth_runs,
    unwrap_to,
)
from lfdc.compiler.vision.homography import apply_homography
from lfdc.compiler.vision.objects import ObjectDetection, is_square
from lfdc.compiler.vision.occluders import OccluderMap
from lfdc.compiler.vision.profile import ObjectProfile, TrackingSpec

# Measurement noise of a fully visible object centre, and of a partly hidden one.
_SIGMA_FULL_M = 0.001
_SIGMA_PARTIAL_M = 0.01
_TOUCH_M = 0.02  # an occluder this close to an object's corner may be over it
_HELD_AREA_RATIO = 0.97  # beside an occluder, trusted only when whole (area noise ~1 %)
# How far an object may be pushed while hidden, per second hidden and at most.
_HIDDEN_SPEED_MPS = 0.3
_HIDDEN_REACH_M = 0.15
_USUAL_AREA_SIGHTINGS = 121  # whole sightings an area is judged against, about 4 s
MIN_CLEAR_SIGHTINGS = 5  # fewer clear of every outline: judge from all
_BIG = 1e6


def robot_poses(h: np.ndarray, corners_px: np.ndarray) -> np.ndarray:
    """(n, 4, 2) marker corners in pixels -> (n, 3) ``x, y, theta`` in the table frame.

    Corners are mapped through the homography first, so perspective does not bend the
    heading; heading points from the centre to the midpoint of corners 0 and 1.
    """
    tab = apply_homography(h, corners_px)
    centre = tab.mean(axis=1)
    # Centre -> midpoint of corners 0 and 1 is half of (0-3) + (1-2); adding the top and
    # bottom edges turned by +90 deg uses all four edges and halves the corner noise.
    side = (tab[:, 0] - tab[:, 3]) + (tab[:, 1] - tab[:, 2])
    across = (tab[:, 1] - tab[:, 0]) + (tab[:, 2] - tab[:, 3])
    front = side + np.column_stack([-across[:, 1], across[:, 0]])
    theta = np.arctan2(front[:, 1], front[:, 0])
    return np.column_stack([centre, theta])


class RobotTracker:
    """Per-robot measurements, dropout bookkeeping and where to search next."""

    def __init__(self, id_min: int, id_max: int, fps: float, spec: TrackingSpec) -> None:
        self.id_min, self.id_max = id_min, id_max
        self.dt = 1.0 / fps
        self.spec = spec
        self.max_speed = spec.robot_max_speed_mps
        self.rows: dict[int, dict[int, tuple[float, float, float]]] = {}
        self._last_px: dict[int, list[tuple[int, np.ndarray]]] = {}
        self._last_tab: dict[int, tuple[int, float, float]] = {}
        self.full_search_after = spec.robot_lost_frames
        self.window_frames = spec.robot_window_frames
        self.window_growth_px = spec.robot_window_growth_px
        self.max_window_half_px = spec.robot_window_max_half_px

    def update(
        self, frame: int, ids: np.ndarray, corners_px: np.ndarray, h: np.ndarray
    ) -> tuple[int, int, bool]:
        """Record one frame's markers; returns (robots seen, recent robots missing, search all)."""
        keep = (ids >= self.id_min) & (ids <= self.id_max)
        ids, corners_px = ids[keep], corners_px[keep]
        seen = 0
        if ids.size:
            poses = robot_poses(h, corners_px)
            for rid, pose, c in zip(ids.tolist(), poses, corners_px, strict=True):
                last = self._last_tab.get(rid)
                if last is not None:
                    gap = frame - last[0]
                    if (
                        gap <= self.spec.misread_window_frames
                        and math.hypot(pose[0] - last[1], pose[1] - last[2])
                        > self.spec.misread_slack_m + self.max_speed * gap * self.dt
                    ):
                        continue  # a misread id far from where that robot just was
                self.rows.setdefault(rid, {})[frame] = (
                    float(pose[0]),
                    float(pose[1]),
                    float(pose[2]),
                )
                self._last_tab[rid] = (frame, float(pose[0]), float(pose[1]))
                hist = self._last_px.setdefault(rid, [])
                hist.append((frame, c.mean(axis=0)))
                del hist[:-2]
                seen += 1
        # Lost for a few frames despite the widening windows: one whole-frame look (it may
        # have been carried off); after that, a wide window every few frames (below).
        gaps = [frame - f for f, _, _ in self._last_tab.values()]
        lost = any(g == self.full_search_after for g in gaps)
        missing = sum(0 < g <= self.window_frames for g in gaps)
        return seen, missing, lost

    def search_regions(
        self, frame: int, half_px: float, shape: tuple[int, int]
    ) -> list[SearchWindow]:
        """Square regions around each recently seen robot's predicted pixel position.

        A robot missed for a few frames gets a window that widens with the frames missed
        (its largest plausible travel), so one bad frame never costs a whole-frame search.
        """
        h, w = shape
        out = []
        for rid, hist in self._last_px.items():
            f1, p1 = hist[-1]
            gap = frame - f1
            pred = p1
            if gap > self.window_frames:
                # Hidden for longer (a hand over it): a wide window around where it was,
                # every fourth frame, until the periodic whole-frame search.
                if gap % self.spec.robot_wide_window_every:
                    continue
                half = min(half_px + self.window_growth_px * gap, self.max_window_half_px)
            else:
                half = half_px + self.window_growth_px * (gap - 1)
                if len(hist) == 2:
                    f0, p0 = hist[0]
                    pred = p1 + (p1 - p0) / max(f1 - f0, 1) * (frame - f1)
            x0, y0 = int(max(pred[0] - half, 0)), int(max(pred[1] - half, 0))
            x1, y1 = int(min(pred[0] + half, w)), int(min(pred[1] + half, h))
            if x1 > x0 and y1 > y0:
                out.append(SearchWindow(x0, y0, x1, y1, rid))
        return out

    def positions(self, frame: int) -> list[tuple[float, float]]:
        """Table positions of the robots seen in the last few frames up to ``frame``."""
        return [(x, y) for f, x, y in self._last_tab.values() if frame - f <= self.window_frames]

    def finish(
        self, n: int, spec: TrackingSpec, occluders: OccluderMap | None = None
    ) -> list[RobotTrack]:
        """Per-robot tracks over ``n`` frames, short dropouts (and hides under an
        occluder) bridged."""
        out = []
        for rid in sorted(self.rows):
            rows = self.rows[rid]
            if len(rows) < spec.min_track_frames:
                continue
            x, y, th = (np.full(n, np.nan) for _ in range(3))
            obs = np.zeros(n, dtype=bool)
            for f, (a, b, c) in rows.items():
                x[f], y[f], th[f], obs[f] = a, b, c, True
            smooth_runs(th, obs, spec.heading_smoothing_frames)
            reach = spec.occluders.robot_clear_m + _TOUCH_M  # past what is cleared around it
            covered = _covered(occluders, x, y, obs, reach)
            valid = bridge_gaps(x, y, th, obs, spec.max_gap_frames, 0.0, excused=covered)
            out.append(RobotTrack(rid, x, y, wrap_angle(th, shift_first=True), obs, valid))
        return out


@dataclass
class _Track:
    track_id: int
    colour: str
    kf: ConstantVelocityKalman
    first: int
    hits: int = 1
    missed: int = 0
    # Frames since the filter last took a measurement, if an occluder hid it meanwhile:
    # pushed while hidden, it may come out further away than the gate.
    hidden: int = 0
    areas: list[float] = field(default_factory=list)
    row_area: dict[int, float] = field(default_factory=dict)  # frame -> area, whole sightings
    # Clean sightings: (x, y, shape, size) of every fully visible detection.
    sightings: list[tuple[float, float, str, tuple[float, float]]] = field(default_factory=list)
    symmetry: float = 0.0
    theta: float = math.nan
    rows: dict[int, tuple[float, float, float, bool]] = field(default_factory=dict)
    # Mark heading minus footprint theta, per frame with a mark seen: resolves the symmetry.
    mark_offsets: list[float] = field(default_factory=list)

    def typical_area(self) -> float:
        # statistics.median: a tenth of numpy's cost on 30 numbers, asked for every frame.
        return statistics.median(self.areas[-30:]) if self.areas else 0.0

    def reach_m(self, spec: TrackingSpec) -> float:
        """Centre to corner of a square of the track's usual area (``first_reach_m`` before
        any)."""
        if not self.areas:
            return spec.first_reach_m
        return spec.reach_per_side * math.sqrt(self.typical_area())


def assign(cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``scipy.optimize.linear_sum_assignment(cost)``; one track or one detection (most
    frames of most demos) is the cheapest entry of its row or column, found without
    importing scipy.optimize (a third of a second of a compile's start)."""
    if cost.shape[0] == 1:
        return np.zeros(1, np.intp), np.array([int(np.argmin(cost[0]))], np.intp)
    if cost.shape[1] == 1:
        return np.array([int(np.argmin(cost[:, 0]))], np.intp), np.zeros(1, np.intp)
    from scipy.optimize import linear_sum_assignment

    return linear_sum_assignment(cost)


class ObjectTracker:
    """Hungarian assignment of object detections to Kalman-predicted tracks, per colour."""

    def __init__(self, spec: TrackingSpec, fps: float) -> None:
        self.spec = spec
        self.dt = 1.0 / fps
        self.lead_in = lead_in_frames(fps)
        self.live: list[_Track] = []
        self.done: list[_Track] = []
        self._next_id = 0

    def update(
        self, frame: int, dets: list[ObjectDetection], occluders: OccluderMap | None = None
    ) -> tuple[int, int, int]:
        """Assign one frame's object detections; returns (full, partial, live tracks missed).

        A track an occluder touches in this frame (``occluders.current``) is held: a partial
        detection does not move its filter (the visible part's centre slides as a hand
        sweeps over it), and missing it costs it nothing.
        """
        for t in self.live:
            t.kf.predict()
        held = [
            occluders is not None
            and occluders.covers(None, *t.kf.position, t.reach_m(self.spec) + _TOUCH_M)
            for t in self.live
        ]
        pairs: list[tuple[int, int]] = []
        cost = np.full((len(self.live), len(dets)), _BIG)
        gate = np.full(len(self.live), self.spec.gate_m)
        if self.live and dets:
            for i, t in enumerate(self.live):
                px, py = t.kf.position
                for j, d in enumerate(dets):
                    if d.colour == t.colour:
                        cost[i, j] = math.hypot(d.x - px, d.y - py)
                if held[i]:  # what shows of it may be any part of its footprint
                    gate[i] += t.reach_m(self.spec)
                gate[i] += min(t.hidden * self.dt * _HIDDEN_SPEED_MPS, _HIDDEN_REACH_M)
            rows, cols = assign(cost)
            pairs = [(i, j) for i, j in zip(rows, cols, strict=True) if cost[i, j] <= gate[i]]
        used_t, used_d = {i for i, _ in pairs}, {j for _, j in pairs}
        full = partial = 0
        for i, j in pairs:
            is_partial = self._apply(self.live[i], frame, dets[j], hold=held[i])
            partial += is_partial
            full += not is_partial
        # A piece of an object half under an occluder is not a new object, and nothing
        # seen inside one is (a patch of the hand itself can pass for a small object).
        for j, d in enumerate(dets):
            if j not in used_d and (
                (occluders is not None and occluders.covers(None, d.x, d.y, 0.0))
                or any(
                    h and t.colour == d.colour and cost[i, j] <= gate[i]
                    for i, (t, h) in enumerate(zip(self.live, held, strict=True))
                )
            ):
                used_d.add(j)
        missed = 0
        keep: list[_Track] = []
        for i, t in enumerate(self.live):
            if i not in used_t:
                confirmed = t.hits >= self.spec.confirm_hits
                if held[i]:  # under the occluder: where it was, not where it was heading
                    t.kf.state[2:] = 0.0
                    t.hidden += 1
                else:
                    t.missed += 1
                    t.hidden += t.hidden > 0
                missed += confirmed
                if (confirmed and t.missed > self.spec.max_missed_frames) or (
                    not confirmed and t.missed > self.spec.unconfirmed_max_missed
                ):
                    self.done.append(t)
                    continue
            keep.append(t)
        self.live = keep
        for j, d in enumerate(dets):
            if j not in used_d:
                t = _Track(
                    self._next_id, d.colour, ConstantVelocityKalman(d.x, d.y, self.dt), frame
                )
                self._next_id += 1
                self._apply(t, frame, d, new=True)
                self.live.append(t)
        return full, partial, missed

    def _apply(
        self, t: _Track, frame: int, d: ObjectDetection, new: bool = False, hold: bool = False
    ) -> bool:
        typical = t.typical_area()
        # Beside an occluder, a smaller notch already says it is partly under it.
        ratio = _HELD_AREA_RATIO if hold else self.spec.partial_area_ratio
        shrunk = typical > 0 and d.area_m2 < ratio * typical
        # No template fits but nothing is missing: something of its colour joined the
        # outline (the painted border of the zone it is pushed into). The centre stands;
        # the outline, so shape and size, is not its own.
        merged = d.shape == "unknown" and typical > 0 and not shrunk
        is_partial = shrunk or (d.shape == "unknown" and not merged)
        if not new:
            if not (is_partial and hold):
                t.kf.update(d.x, d.y, _SIGMA_PARTIAL_M if is_partial else _SIGMA_FULL_M)
                t.hidden = 0
            else:
                t.hidden += 1
            t.hits += 1
            t.missed = 0
        theta = d.theta
        if d.symmetry_rad == 0 and math.isfinite(d.heading):
            theta = d.heading  # a marked cylinder: the mark is its only orientation
        if d.symmetry_rad > 0 and math.isfinite(t.theta):
            theta = unwrap_to(theta, t.theta, d.symmetry_rad)
        elif d.symmetry_rad == 0 and math.isfinite(theta) and math.isfinite(t.theta):
            theta = unwrap_to(theta, t.theta, 2 * math.pi)
        if not is_partial:
            if not merged:
                t.areas.append(d.area_m2)
                t.row_area[frame] = d.area_m2
                t.sightings.append((d.x, d.y, d.shape, d.size_m))
                t.symmetry = d.symmetry_rad
            else:
                theta = t.theta
            if math.isfinite(theta):
                t.theta = theta
                if math.isfinite(d.heading):
                    t.mark_offsets.append(d.heading - theta)
            t.rows[frame] = (d.x, d.y, theta, False)
        else:
            px, py = t.kf.position
            t.rows[frame] = (float(px), float(py), t.theta, True)
        return is_partial

    def finish(
        self,
        n: int,
        table: ObjectProfile,
        zones: tuple[ObjectTrack, ...] = (),
        occluders: OccluderMap | None = None,
    ) -> list[ObjectTrack]:
        """Per-object tracks: rejoined across long hides, short dropouts bridged; shape and
        size judged from sightings clear of the ``zones``' outlines of the object's colour.

        Frames an occluder covers do not count towards a gap's length, and an object
        hidden by one at the start or end of its track is held where it was seen."""
        # Seen whole in enough frames in a row: a patch of colour that flickers in and out
        # (a hand's edge against a zone of its colour) is not an object.
        tracks = sorted(
            (
                t
                for t in self.done + self.live
                if _longest_clean_run(t) >= self.spec.min_track_frames
            ),
            key=lambda t: t.first,
        )
        tracks = _rejoin(tracks, self.spec)
        for t in tracks:
            _flag_small_sightings(t, self.spec, occluders)
        out = []
        for t in tracks:
            x, y, th = (np.full(n, np.nan) for _ in range(3))
            obs, part = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
            for f, (a, b, c, p) in t.rows.items():
                x[f], y[f], th[f] = a, b, c
                part[f], obs[f] = p, not p
            # Partly hidden frames are bridged from the clean frames around them when the
            # gap allows; only where it does not do they keep the filter's estimate.
            kx, ky, kth = x.copy(), y.copy(), th.copy()
            redo = part.copy()
            for k in range(1, self.spec.partial_margin_frames + 1):
                redo[:-k] |= part[k:]
                redo[k:] |= part[:-k]
            redo &= obs | part
            x[redo], y[redo], th[redo] = np.nan, np.nan, np.nan
            shape, size = _shape_and_size(t, zones, self.spec)
            template = table.shapes[shape].template if shape in table.shapes else None
            if template == "rectangle" and is_square(*size, self.spec.detection.square_tolerance):
                # Its sides split by noise put each face 0.3 mm off: a contact's millimetre.
                side = math.sqrt(size[0] * size[1])
                size = (side, side)
            symmetry = _resolve_mark(th, t, self.spec.min_mark_sightings)
            period = symmetry if symmetry > 0 else 2 * math.pi
            clean = obs & ~redo
            reach = max(size) / 2 if all(map(math.isfinite, size)) else table.min_side_m
            covered = _covered(occluders, x, y, clean, reach)
            valid = bridge_gaps(
                x,
                y,
                th,
                clean,
                self.spec.max_gap_frames,
                self.spec.static_gap_tolerance_m,
                period,
                excused=covered,
                # An object moves only when pushed, and its hide's ends do not say when: their
                # rates would swing a box pushed off just after the hand left backwards first.
                rates_across_hides=False,
            )
            _hold_ends(x, y, th, valid, covered, redo, self.lead_in)
            keep = redo & ~valid
            x[keep], y[keep], th[keep] = kx[keep], ky[keep], kth[keep]
            valid |= redo
            kind = _special_kind(table, t.colour, shape)
            out.append(
                ObjectTrack(
                    len(out),
                    kind,
                    t.colour,
                    shape,
                    size,
                    symmetry,
                    x,
                    y,
                    wrap_angle(th, shift_first=True),
                    obs,
                    part,
                    valid,
                    covered & valid,
                )
            )
        return out


def _covered(
    occluders: OccluderMap | None, x: np.ndarray, y: np.ndarray, clean: np.ndarray, reach_m: float
) -> np.ndarray:
    """Frames, not cleanly seen, where an occluder comes within ``reach_m`` of where the
    thing was last or is next cleanly seen."""
    out = np.zeros(len(clean), dtype=bool)
    seen = np.flatnonzero(clean)
    if occluders is None or not occluders.masks or not seen.size:
        return out
    for f in occluders.frames():
        if f >= len(clean) or clean[f]:
            continue
        k = int(np.searchsorted(seen, f))
        near = [seen[i] for i in (k - 1, k) if 0 <= i < len(seen)]
        out[f] = any(occluders.covers(int(f), x[r], y[r], reach_m) for r in near)
    return out


def _hold_ends(
    x: np.ndarray,
    y: np.ndarray,
    theta: np.ndarray,
    valid: np.ndarray,
    covered: np.ndarray,
    partial: np.ndarray,
    lead_in: int,
) -> None:
    """Hold a track's first and last valid pose, in place, over the hidden or partly hidden
    frames just before (back to the first frame) and after it when an occluder covered any
    of them, or when they are all partial and reach the video's first or last frame: an
    object under a hand stays put (the filter's estimate would follow the visible part's
    centre). A track first seen, whole or in part, within the video's first ``lead_in``
    frames was there from its start: the camera began on it (see :func:`lead_in_frames`)."""
    idx = np.flatnonzero(valid)
    if not idx.size:
        return
    for end, step in ((int(idx[0]), -1), (int(idx[-1]), 1)):
        f = end + step
        run = []
        while 0 <= f < len(valid) and not valid[f] and (covered[f] or partial[f]):
            run.append(f)
            f += step
        # Before its first sighting only when hidden since the video began (or first seen
        # in its lead-in): otherwise the spot was seen empty before the hand came, and it
        # appears when it is first seen (as it leaves when the spot is first seen empty).
        # Seen in part to the video's last frame, it was there all along, whatever hid it.
        first = run[-1] if run else end
        if step == -1 and 0 < first < lead_in:
            run += list(range(first - 1, -1, -1))
        if not run:
            continue
        edge = run[-1] == 0 or (run[-1] == len(valid) - 1 and partial[run].all())
        if edge or (step == 1 and covered[run].any()):
            x[run], y[run], theta[run] = x[end], y[end], theta[end]
            valid[run] = True


def _shape_and_size(
    t: _Track, zones: tuple[ObjectTrack, ...], spec: TrackingSpec
) -> tuple[str, tuple[float, float]]:
    """Majority shape and median size over the track's clean sightings, leaving out those
    that touch the painted outline of a zone of its colour: merged with it, the outline is
    not the object's own (a box pushed onto its zone's border reads centimetres larger)."""
    if not t.sightings:
        return "unknown", (math.nan, math.nan)
    xy = np.array([(x, y) for x, y, _, _ in t.sightings])
    sizes = np.array([size for *_, size in t.sightings])
    reach = sizes.max(axis=1) * spec.reach_per_side + spec.outline_margin_m
    touching = np.zeros(len(xy), dtype=bool)
    for z in zones:
        if z.colour != t.colour:
            continue
        c, s = math.cos(-float(z.theta[0])), math.sin(-float(z.theta[0]))
        rel = xy - (float(z.x[0]), float(z.y[0]))
        dx = np.abs(c * rel[:, 0] - s * rel[:, 1]) - z.size_m[0] / 2
        dy = np.abs(s * rel[:, 0] + c * rel[:, 1]) - z.size_m[1] / 2
        outside = np.hypot(np.maximum(dx, 0), np.maximum(dy, 0))
        to_outline = np.where((dx < 0) & (dy < 0), -np.maximum(dx, dy), outside)
        touching |= to_outline < reach
    clear = ~touching if (~touching).sum() >= MIN_CLEAR_SIGHTINGS else np.ones(len(xy), bool)
    shapes = Counter(shape for (_, _, shape, _), ok in zip(t.sightings, clear, strict=True) if ok)
    return shapes.most_common(1)[0][0], tuple(float(v) for v in np.median(sizes[clear], axis=0))


def _resolve_mark(theta: np.ndarray, t: _Track, min_sightings: int) -> float:
    """Shift a track's footprint angles onto its mark's heading; returns the symmetry left.

    The footprint angle is continuous but only known up to the shape's symmetry; a mark
    seen ``min_sightings`` times fixes the multiple (circular mean of heading - theta, rounded).
    """
    if len(t.mark_offsets) < min_sightings:
        return t.symmetry
    off = np.asarray(t.mark_offsets)
    mean = float(np.angle(np.mean(np.exp(1j * off))))
    if t.symmetry > 0:
        mean = t.symmetry * round(mean / t.symmetry)
    theta += mean
    return 2 * math.pi


def _special_kind(table: ObjectProfile, colour: str, shape: str) -> str:
    for sp in table.special:
        if sp.colour == colour and (sp.shape is None or sp.shape == shape):
            return sp.kind
    return "object"


def _flag_small_sightings(t: _Track, spec: TrackingSpec, occluders: OccluderMap | None) -> None:
    """Mark as partial the sightings smaller than the usual by ``partial_area_ratio``, or beside an
    occluder by the live tracker's stricter ratio there: judged live against the sightings
    so far, a track born half hidden (under a hand, or a hand of nearly its colour that
    the occluder map misses) took its first, small sightings for whole, and their centres
    are centimetres off. The usual is the median of the nearest sightings, before and
    after: uneven light makes an object's outline 15 % smaller in one corner than another.
    """
    if not t.row_area:
        return
    ratio = spec.partial_area_ratio
    frames = sorted(t.row_area)
    areas = np.array([t.row_area[f] for f in frames])
    usual = _nearest_median(areas, _USUAL_AREA_SIGHTINGS)
    for f, area, typical in zip(frames, areas, usual, strict=True):
        row = t.rows.get(f)
        if row is None or row[3] or area >= _HELD_AREA_RATIO * typical:
            continue
        reach = spec.reach_per_side * math.sqrt(typical) + _TOUCH_M
        if area < ratio * typical or (
            occluders is not None and occluders.covers(f, row[0], row[1], reach)
        ):
            t.rows[f] = (*row[:3], True)


def _nearest_median(values: np.ndarray, count: int) -> np.ndarray:
    """The median of the ``count`` values nearest each (a window shifted, not padded, at
    the ends: a track's first sightings are its most doubtful)."""
    n = len(values)
    if n <= count:
        return np.full(n, np.median(values))
    medians = np.median(sliding_window_view(values, count), axis=1)
    start = np.clip(np.arange(n) - count // 2, 0, n - count)
    return medians[start]


def _longest_clean_run(t: _Track) -> int:
    """The most consecutive frames in which the track was seen whole."""
    best = run = 0
    last = -2
    for f in sorted(f for f, row in t.rows.items() if not row[3]):
        run = run + 1 if f == last + 1 else 1
        best, last = max(best, run), f
    return best


def _rejoin(tracks: list[_Track], spec: TrackingSpec) -> list[_Track]:
    """Join tracks of one colour that are one object seen by turns: never both seen whole
    in the same frame, and where one was last seen whole is within the gate, widened by
    the object's reach, of where the other was first. That is an object hidden and back,
    one whose pieces either side of a hand began a track each, or one that was pushed out
    of its track's reach while hidden and found again by it later."""
    out: list[_Track] = []
    for t in tracks:
        whole = [f for f, row in t.rows.items() if not row[3]]
        start = t.rows[min(whole, default=min(t.rows))]
        first = min(t.rows)
        best = None
        for prev in out:
            if prev.colour != t.colour or any(
                f in prev.rows and not prev.rows[f][3] for f in whole
            ):
                continue  # both seen whole at once: two objects
            before = [f for f in prev.rows if f < first]
            if not before:
                continue
            # Its last whole sighting: a partial row is the filter's guess, which the sliver
            # of it an occluder left showing last may have pulled centimetres off.
            end = prev.rows[max((f for f in before if not prev.rows[f][3]), default=max(before))]
            reach = max(prev.reach_m(spec), t.reach_m(spec))
            if math.hypot(start[0] - end[0], start[1] - end[1]) <= spec.gate_m + reach:
                best = prev
        if best is None:
            out.append(t)
            continue
        # Where both have a row, a whole sighting beats a partial one, else the newer's.
        for f, row in t.rows.items():
            if f not in best.rows or best.rows[f][3] or not row[3]:
                best.rows[f] = row
        best.sightings.extend(t.sightings)
        best.row_area.update(t.row_area)
    return out
