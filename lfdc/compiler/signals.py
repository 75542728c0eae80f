"""Per-frame interaction signals from tracks: gaps, contacts, proximity and motion flags.

These are the ingredients of the paper's segment vector theta_r: object-robot contact phi,
object-object contact psi, robot-robot proximity omega, and the motion flags f(Ro), f(Rr).
Every binary signal goes through hysteresis and a minimum duration, so tracking jitter
makes no interactions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import binary_dilation, median_filter

from lfdc.compiler.tracks import ObjectTrack, Tracks, lead_in_frames
from lfdc.dsl.header import CompileSettings
from lfdc.geometry import convex_polygon_distance, convex_polygon_gap
from lfdc.series import true_runs


def fill_gaps(values: np.ndarray) -> np.ndarray:
    """Replace NaNs by the nearest valid value (held at both ends)."""
    out = np.array(values, dtype=np.float64)
    ok = np.isfinite(out)
    if not ok.any():
        return np.zeros_like(out)
    idx = np.arange(len(out))
    out[~ok] = np.interp(idx[~ok], idx[ok], out[ok])
    return out


def smooth(values: np.ndarray, half_window: int) -> np.ndarray:
    """Centred moving average (edges use the window that fits)."""
    if half_window <= 0 or len(values) == 0:
        return np.asarray(values, dtype=np.float64)
    k = 2 * half_window + 1
    padded = np.pad(values, half_window, mode="edge")
    return np.convolve(padded, np.ones(k) / k, mode="valid")


def speed(x: np.ndarray, y: np.ndarray, fps: float, half_window: int = 3) -> np.ndarray:
    """Speed (m/s) from positions smoothed over ``2 * half_window + 1`` frames, after a
    5-frame median: a position off for a frame or two (the first frame of a noisy video)
    is a glitch, not motion, while a ramp (motion starting) passes a median unchanged."""
    xs, ys = (
        smooth(median_filter(fill_gaps(v), size=5, mode="mirror"), half_window) for v in (x, y)
    )
    return np.hypot(np.gradient(xs), np.gradient(ys)) * fps


def angular_speed(
    theta: np.ndarray, fps: float, max_turn_rad_s: float, half_window: int = 15
) -> np.ndarray:
    """|d theta / dt| (rad/s) over ``2 * half_window`` frames of a median-filtered angle.

    A contour's orientation is quantised by the pixel grid and bent by whatever touches the
    object (a zone's painted border of the same colour): it jumps by up to ~0.15 rad, for a
    few frames at a time, while the object stands still. The median removes short jumps and
    the one-second difference spreads the rest below ``object_turning_rad_s``, which a pushed
    turn (0.4 rad/s and more in the demonstrations) clears. A longer-lived jump (an outline
    joined by its zone's border for half a second, 18 degrees off) is faster than any push
    turns a box, ``max_turn_rad_s``: such steps are taken out before the difference.
    """
    n = len(theta)
    if n < 2:
        return np.zeros(n)
    th = median_filter(fill_gaps(theta), size=9, mode="nearest")
    step = np.diff(th)
    step[np.abs(step) > max_turn_rad_s / fps] = 0.0
    th = np.concatenate(([0.0], np.cumsum(step)))
    idx = np.arange(n)
    lo, hi = np.maximum(idx - half_window, 0), np.minimum(idx + half_window, n - 1)
    # Over the whole window even where the video's ends cut it short: the median's edge
    # is noisier, and a turn seen for less than the window is not yet a turn.
    return np.abs(th[hi] - th[lo]) * fps / max(2 * half_window, 1)


def debounce(mask: np.ndarray, min_frames: int) -> np.ndarray:
    """Remove runs (of either value) shorter than ``min_frames``, shortest first."""
    out = np.asarray(mask, dtype=bool).copy()
    if len(out) == 0 or min_frames <= 1:
        return out
    changed = True
    while changed:
        changed = False
        edges = np.flatnonzero(np.diff(out.astype(np.int8))) + 1
        starts = np.concatenate([[0], edges])
        ends = np.concatenate([edges, [len(out)]])
        lengths = ends - starts
        inner = [(lengths[i], i) for i in range(1, len(starts) - 1) if lengths[i] < min_frames]
        if inner:
            _, i = min(inner)
            out[starts[i] : ends[i]] = ~out[starts[i]]
            changed = True
    return out


def hold_through(mask: np.ndarray, unseen: np.ndarray, only: bool | None = None) -> np.ndarray:
    """``mask`` with each run of ``unseen`` frames set to the value on both sides of it,
    when that is the same (and is ``only``, if given): what changes and changes back while
    an occluder hides the object is the interpolation's doing, not the demonstration's. A
    run the value differs across keeps its one change; so does a run at either end of the
    video, which has one side only: a robot seen for two frames before a hand covers it
    (the hide, widened, starts at frame 0) came near another when its bridge says, not
    since frame 0."""
    out = np.asarray(mask, dtype=bool).copy()
    for a, b in true_runs(unseen):
        if a == 0 or b == len(out):
            continue
        before, after = out[a - 1], out[b]
        if before == after and (only is None or before == only):
            out[a:b] = before
    return out


def _before_first_sighting(valid: np.ndarray, lead_in: int) -> np.ndarray:
    """The frames before the first ``valid`` one, when that comes after ``lead_in`` frames."""
    out = np.zeros(len(valid), dtype=bool)
    first = int(np.argmax(valid)) if valid.any() else len(valid)
    if first >= lead_in:
        out[:first] = True
    return out


def _widen(frames: np.ndarray, margin_frames: int) -> np.ndarray:
    """``frames`` and the ``margin_frames`` either side of each run of them."""
    return binary_dilation(frames, iterations=margin_frames) if frames.any() else frames


def hysteresis(values: np.ndarray, on_below: float, off_above: float) -> np.ndarray:
    """True once ``values`` drops below ``on_below``, until it rises above ``off_above``."""
    out = np.zeros(len(values), dtype=bool)
    state = False
    for i, v in enumerate(values):
        if not np.isfinite(v):
            out[i] = state
            continue
        if state and v > off_above:
            state = False
        elif not state and v < on_below:
            state = True
        out[i] = state
    return out


def footprint_vertices(
    obj: ObjectTrack, x: np.ndarray, y: np.ndarray, theta: np.ndarray
) -> np.ndarray:
    """(T, K, 2) polygon vertices of a box or triangle footprint in every frame."""
    w, h = obj.size_m
    if obj.shape == "triangle":
        r = w / math.sqrt(3.0)  # circumradius of an equilateral triangle of side w
        local = np.array([[r * math.cos(a), r * math.sin(a)] for a in (0.0, 2.0944, 4.1888)])
    else:
        local = np.array([[w / 2, h / 2], [-w / 2, h / 2], [-w / 2, -h / 2], [w / 2, -h / 2]])
    th = np.nan_to_num(theta)
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    vx = x[:, None] + c * local[None, :, 0] - s * local[None, :, 1]
    vy = y[:, None] + s * local[None, :, 0] + c * local[None, :, 1]
    return np.stack([vx, vy], axis=-1)


def point_polygon_gap(px: np.ndarray, py: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Distance (T,) from points to convex polygons (T, K, 2); 0 inside."""
    return np.maximum(convex_polygon_distance(np.stack([px, py], axis=-1), vertices), 0.0)


def square_vertices(x: np.ndarray, y: np.ndarray, theta: np.ndarray, side_m: float) -> np.ndarray:
    """(T, 4, 2) corners of a square footprint (a robot's body) in every frame."""
    h = side_m / 2
    local = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
    c, s = np.cos(theta)[:, None], np.sin(theta)[:, None]
    vx = x[:, None] + c * local[None, :, 0] - s * local[None, :, 1]
    vy = y[:, None] + s * local[None, :, 0] + c * local[None, :, 1]
    return np.stack([vx, vy], axis=-1)


def object_footprint(obj: ObjectTrack, centre: np.ndarray) -> np.ndarray | None:
    """(T, K, 2) corners of a box's or triangle's footprint at ``centre`` (T, 2) in every
    frame; None for a cylinder, which is round.

    The angle is median-filtered: a contour's orientation flickers for a frame or two (see
    angular_speed), and at a corner a few hundredths of a radian is a millimetre.
    """
    if obj.shape == "cylinder":
        return None
    theta = (
        median_filter(fill_gaps(obj.theta), size=5, mode="nearest")
        if np.isfinite(obj.theta).any()
        else np.zeros(len(centre))
    )
    return footprint_vertices(obj, centre[:, 0], centre[:, 1], theta)


def robot_object_gap(
    body: np.ndarray, obj: ObjectTrack, centre: np.ndarray, footprint: np.ndarray | None
) -> np.ndarray:
    """Edge-to-edge gap (m) between a robot's square ``body`` (T, 4, 2) and an object (NaN
    when unseen): its ``footprint`` polygon, or for a cylinder a disc round ``centre``."""
    if footprint is None:
        gap = point_polygon_gap(centre[:, 0], centre[:, 1], body) - obj.size_m[0] / 2
    else:
        gap = convex_polygon_gap(body, footprint)
    return np.where(obj.valid, gap, np.nan)


def follow_pushers(
    xy: np.ndarray, hidden: np.ndarray, gap: np.ndarray, robot_xy: np.ndarray, push_reach_m: float
) -> bool:
    """Re-bridge, in place, each hide (``hidden`` run) an object moved across: it stood
    where it was last seen until a robot reached it, then went with that robot to where it
    was next seen, as objects move only when pushed. The tracker's chord has it drift off
    from the start and the robot catch up late: a contact begun under a hand would start
    when the hand left. ``gap`` (T, R) is the object's gap to each robot along the chord;
    the pusher is the robot by it when it is seen again that came furthest its way.
    True if anything changed."""
    changed = False
    n = len(xy)
    for a, b in true_runs(hidden):
        if a == 0 or b >= n:
            continue
        p0, p1 = xy[a - 1].copy(), xy[b].copy()
        move = p1 - p0
        dist = float(np.hypot(*move))
        if dist < 0.003:
            continue
        unit = move / dist
        best: tuple[float, np.ndarray] | None = None
        for j in range(robot_xy.shape[1]):
            if not np.isfinite(gap[b, j]) or gap[b, j] > push_reach_m:
                continue  # not by it when it was seen again
            # It starts to move once the robot has come as far as it was short of it.
            progress = (robot_xy[a - 1 : b + 1, j] - robot_xy[a - 1, j]) @ unit
            progress -= max(float(gap[a - 1, j]), 0.0)
            if progress[-1] >= 0.5 * dist and (best is None or progress[-1] > best[0]):
                best = (float(progress[-1]), progress)
        if best is None:
            continue
        pushed, progress = best
        share = np.maximum.accumulate(np.clip(progress / pushed, 0.0, 1.0))[1:-1]
        xy[a:b] = p0 + share[:, None] * move
        changed = True
    return changed


@dataclass(frozen=True)
class Signals:
    """Interaction signals of a demo, one row per frame.

    Arrays are indexed ``[frame, robot]`` or ``[frame, robot, object]`` in the order of
    ``robot_ids`` and ``object_index`` (the tracked objects that are not zones).
    """

    fps: float
    robot_ids: tuple[int, ...]
    object_index: tuple[int, ...]  # positions in tracks.objects
    robot_xy: np.ndarray  # (T, R, 2)
    robot_theta: np.ndarray  # (T, R)
    robot_velocity: np.ndarray  # (T, R, 2) m/s, from smoothed positions
    robot_speed: np.ndarray  # (T, R) m/s
    robot_forward: np.ndarray  # (T, R) signed speed along the heading, m/s
    robot_moving: np.ndarray  # (T, R) bool
    object_xy: np.ndarray  # (T, O, 2)
    object_theta: np.ndarray  # (T, O) unwrapped, NaN for round objects
    object_visible: np.ndarray  # (T, O) bool
    object_moving: np.ndarray  # (T, O) bool
    object_giving: np.ndarray  # (T, O) bool: moving, or turning slowly under a push
    gap: np.ndarray  # (T, R, O) robot-object edge gap, m
    contact: np.ndarray  # (T, R, O) bool, phi
    near: np.ndarray  # (T, R, O) bool: within the approach zone of the object
    robot_near: np.ndarray  # (T, R, R) bool, omega
    object_contact: np.ndarray  # (T, O, O) bool, psi
    in_zone: np.ndarray  # (T, O, Z) bool: object centre inside zone z

    @property
    def frame_count(self) -> int:
        return int(self.robot_xy.shape[0])


def unwrap_nan(theta: np.ndarray, period: float) -> np.ndarray:
    """Unwrap an angle defined modulo ``period`` across frames, keeping NaNs."""
    out = np.full(len(theta), np.nan)
    ok = np.isfinite(theta)
    if ok.any():
        scaled = theta[ok] * (2 * math.pi / period)
        out[ok] = np.unwrap(scaled) * (period / (2 * math.pi))
    return out


def compute_signals(tracks: Tracks, settings: CompileSettings) -> Signals:
    """Every interaction signal of ``tracks`` under the thresholds in ``settings``."""
    fps = tracks.fps
    t = tracks.frame_count
    min_frames = settings.min_event_frames
    robots = tracks.robots
    objects = [i for i, o in enumerate(tracks.objects) if o.kind != "zone"]
    zones = [o for o in tracks.objects if o.kind == "zone"]
    rx = np.stack([fill_gaps(r.x) for r in robots], axis=1) if robots else np.zeros((t, 0))
    ry = np.stack([fill_gaps(r.y) for r in robots], axis=1) if robots else np.zeros((t, 0))
    rth = (
        np.stack([fill_gaps(np.unwrap(np.nan_to_num(r.theta))) for r in robots], axis=1)
        if robots
        else np.zeros((t, 0))
    )
    n_r, n_o = len(robots), len(objects)
    rvel = np.zeros((t, n_r, 2))
    rspeed = np.zeros((t, n_r))
    rfwd = np.zeros((t, n_r))
    rmoving = np.zeros((t, n_r), dtype=bool)
    half = settings.velocity_half_window_frames
    for j in range(n_r):
        xs, ys = smooth(rx[:, j], half), smooth(ry[:, j], half)
        vx, vy = np.gradient(xs) * fps, np.gradient(ys) * fps
        rvel[:, j, 0], rvel[:, j, 1] = vx, vy
        rspeed[:, j] = np.hypot(vx, vy)
        rfwd[:, j] = vx * np.cos(rth[:, j]) + vy * np.sin(rth[:, j])
        turning = np.abs(np.gradient(smooth(rth[:, j], half))) * fps > settings.robot_turning_rad_s
        on = (rspeed[:, j] > settings.motion_speed_mps) | turning
        rmoving[:, j] = debounce(on, min_frames)

    bodies = [
        square_vertices(rx[:, j], ry[:, j], rth[:, j], settings.robot_size_m) for j in range(n_r)
    ]
    # Positions an occluder or a partial view left to interpolation: what a signal does
    # there is the interpolation's, not the demonstration's.
    hidden = [o.occluded | (o.valid & ~o.observed) for o in (tracks.objects[i] for i in objects)]
    # And the frames either side of a hide: a sighting as a hand leaves is still millimetres
    # off (its blurred edge, a part still under it). Motion, zone entries and object pairs
    # hold through them either way. A robot's contacts and proximity hold on through them
    # and through the robot's own hides, where its bridge drifts, but a contact made and
    # broken unseen stays: a robot may truly reach an object, or another robot, unseen.
    margin = settings.hide_margin_frames
    held = [_widen(h, margin) for h in hidden]
    robot_held = [_widen(r.valid & ~r.observed, margin) for r in robots]
    # Before a robot is first seen (a hand over it from the start) its position is its first
    # sighting's, carried back: what it is near or touching then came about unseen, and is
    # dated to that sighting, not to frame 0 (unless it is seen within the lead-in).
    unseen_yet = [_before_first_sighting(r.valid, lead_in_frames(fps)) for r in robots]
    rxy = np.stack([rx, ry], axis=-1)
    oxy = np.zeros((t, n_o, 2))
    oth = np.full((t, n_o), np.nan)
    ovis = np.zeros((t, n_o), dtype=bool)
    omoving = np.zeros((t, n_o), dtype=bool)
    ogiving = np.zeros((t, n_o), dtype=bool)
    gap = np.full((t, n_r, n_o), np.nan)
    for k, idx in enumerate(objects):
        obj = tracks.objects[idx]
        oxy[:, k, 0], oxy[:, k, 1] = fill_gaps(obj.x), fill_gaps(obj.y)
        ovis[:, k] = obj.valid
        if obj.shape != "cylinder" and np.isfinite(obj.theta).any():
            oth[:, k] = fill_gaps(unwrap_nan(obj.theta, obj.symmetry_rad or 2 * math.pi))
        footprint = object_footprint(obj, oxy[:, k])
        for j in range(n_r):
            gap[:, j, k] = robot_object_gap(bodies[j], obj, oxy[:, k], footprint)
        if follow_pushers(oxy[:, k], hidden[k], gap[:, :, k], rxy, settings.push_reach_m):
            footprint = object_footprint(obj, oxy[:, k])
            for j in range(n_r):
                gap[:, j, k] = robot_object_gap(bodies[j], obj, oxy[:, k], footprint)
        v = speed(obj.x, obj.y, fps)
        max_turn = settings.max_turn_rad_s
        spin = (
            angular_speed(oth[:, k], fps, max_turn) if np.isfinite(oth[:, k]).any() else np.zeros(t)
        )
        # A box turns, or creeps, only when pushed: its outline's angle flickering or its
        # centre drifting by a millimetre with no robot by it (a hand sweeping past, the
        # painted border of its zone) is not motion. Faster than ``motion_speed_mps`` it
        # moves whatever is near (a leader drives itself).
        gaps = np.where(np.isfinite(gap[:, :, k]), gap[:, :, k], np.inf)
        pushed = gaps.min(axis=1, initial=np.inf) < settings.push_reach_m
        slow = (v > settings.motion_speed_mps * settings.pushed_speed_ratio) | (
            spin > settings.object_turning_rad_s
        )
        moving = debounce(
            ((slow & pushed) | (v > settings.motion_speed_mps)) & ovis[:, k], min_frames
        )
        # Two robots turning a heavy box at 3 degrees a second: no motion to start or stop
        # at a frame (its start is a blur over seconds, no keypoint), but the box gives
        # under the push, and the pushers' labels change with it. The contour's jitter,
        # spread over two seconds, stays below ``slow_turn_rad_s``.
        giving = moving.copy()
        if np.isfinite(oth[:, k]).any():
            creep = angular_speed(oth[:, k], fps, max_turn, half_window=round(fps))
            slow_turn = creep > settings.slow_turn_rad_s
            giving |= debounce(slow_turn & pushed & ovis[:, k], min_frames)
        omoving[:, k] = hold_through(moving, held[k])
        ogiving[:, k] = hold_through(giving, held[k])

    # Hysteresis at the camera's resolution (~1.3 mm a pixel in the simulator's footage):
    # contact begins within about a pixel and ends only past two.
    on_at, off_at = settings.contact_distance_m, settings.contact_release_m
    contact = np.zeros_like(gap, dtype=bool)
    near = np.zeros_like(gap, dtype=bool)
    # The approach zone: pre-contact points sit ~2.5 cm off the surface.
    near_m, near_off = settings.near_distance_m, settings.near_distance_m + settings.near_release_m
    for j in range(n_r):
        for k in range(n_o):
            g = gap[:, j, k]
            contact[:, j, k] = hold_through(
                debounce(hysteresis(g, on_at, off_at), min_frames), hidden[k]
            )
            contact[:, j, k] = hold_through(contact[:, j, k], held[k] | robot_held[j], only=True)
            near[:, j, k] = debounce(hysteresis(g, near_m, near_off), min_frames)
            contact[:, j, k] &= ~unseen_yet[j]
            near[:, j, k] &= ~unseen_yet[j]

    robot_near = np.zeros((t, n_r, n_r), dtype=bool)
    prox = settings.proximity_distance_m
    for a in range(n_r):
        for b in range(a + 1, n_r):
            d = np.hypot(rx[:, a] - rx[:, b], ry[:, a] - ry[:, b])
            m = debounce(hysteresis(d, prox, prox * settings.proximity_release_ratio), min_frames)
            m = hold_through(m, robot_held[a] | robot_held[b], only=True)
            m &= ~(unseen_yet[a] | unseen_yet[b])
            robot_near[:, a, b] = robot_near[:, b, a] = m

    object_contact = np.zeros((t, n_o, n_o), dtype=bool)
    for a in range(n_o):
        for b in range(a + 1, n_o):
            oa, ob = tracks.objects[objects[a]], tracks.objects[objects[b]]
            reach = (max(oa.size_m) + max(ob.size_m)) / 2
            d = np.hypot(*(oxy[:, a] - oxy[:, b]).T) - reach
            m = debounce(hysteresis(d, on_at, off_at), min_frames) & ovis[:, a] & ovis[:, b]
            m = hold_through(m, held[a] | held[b])
            object_contact[:, a, b] = object_contact[:, b, a] = m

    in_zone = np.zeros((t, n_o, len(zones)), dtype=bool)
    for z, zone in enumerate(zones):
        zx, zy = float(np.nanmedian(zone.x)), float(np.nanmedian(zone.y))
        hw, hh = zone.size_m[0] / 2, zone.size_m[1] / 2
        for k in range(n_o):
            inside = (np.abs(oxy[:, k, 0] - zx) <= hw) & (np.abs(oxy[:, k, 1] - zy) <= hh)
            in_zone[:, k, z] = hold_through(debounce(inside & ovis[:, k], min_frames), held[k])

    return Signals(
        fps=fps,
        robot_ids=tuple(r.robot_id for r in robots),
        object_index=tuple(objects),
        robot_xy=rxy,
        robot_theta=rth,
        robot_velocity=rvel,
        robot_speed=rspeed,
        robot_forward=rfwd,
        robot_moving=rmoving,
        object_xy=oxy,
        object_theta=oth,
        object_visible=ovis,
        object_moving=omoving,
        object_giving=ogiving,
        gap=gap,
        contact=contact,
        near=near,
        robot_near=robot_near,
        object_contact=object_contact,
        in_zone=in_zone,
    )
