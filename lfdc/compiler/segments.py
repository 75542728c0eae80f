"""Per-robot segments of a demo and the features the skill classifier reads.

A robot's timeline is cut at every keypoint it takes part in, at every change of its own
motion (starts, stops, reverses, slows to a creep or a crawl), at every behaviour trigger
and wherever an object starts or stops giving under a push; each piece becomes one
:class:`RobotSegment` with a feature vector (the paper's theta_r summarised over the
piece).
The decision tree of :mod:`lfdc.compiler.classifier` labels the pieces; consecutive pieces
with the same label and target merge into one segment.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, replace

import numpy as np

from lfdc.compiler.keypoints import DemoKeypoint
from lfdc.compiler.signals import Signals, debounce

SLOW_MPS = 0.06  # below this a moving robot is creeping (move to contact, pushing)
CRAWL_MPS = 0.03  # ... and below this it is turning on the spot or pressing on

FEATURES: tuple[str, ...] = (
    "contact_start",
    "contact_end",
    "contact_frac",
    "near_start",
    "near_end",
    "near_frac",
    "gap_start_m",
    "gap_end_m",
    "gap_delta_m",
    "object_moving_frac",
    "object_turn_rad",
    "object_shift_m",
    "object_moves_alone",
    "toward_object_mps",
    "moving_frac",
    "path_m",
    "net_shift_m",
    "mean_speed_mps",
    "backward_frac",
    "duration_s",
    "robot_near_end",
    "target_appeared",
    "since_contact_s",
    "until_contact_s",
    "gap_mean_m",
    "gap_max_m",
    "pushed_by_other_frac",
)

# Context horizon (s): how far before and after a piece the classifier looks for contacts.
CONTEXT_S = 10.0


@dataclass(frozen=True)
class RobotSegment:
    """Frames ``start..end`` (end exclusive) of one demo robot, about one target object."""

    robot: int  # demo marker id
    start: int
    end: int
    target: int | None  # object position in Signals (not a zone)
    features: tuple[float, ...]
    label: str = "unlabelled"

    def feature(self, name: str) -> float:
        return self.features[FEATURES.index(name)]


def _cuts_for(sig: Signals, j: int, keypoints: list[DemoKeypoint], min_frames: int) -> list[int]:
    rid = sig.robot_ids[j]
    cuts = {0, sig.frame_count}
    for kp in keypoints:
        if rid in kp.robots or kp.type == "behaviour_trigger":
            cuts.add(kp.frame)
    moving = sig.robot_moving[:, j]
    backward = debounce((sig.robot_forward[:, j] < -0.01) & moving, min_frames)
    # Creeping in to touch is slower than driving to the approach point.
    slow = debounce((sig.robot_speed[:, j] < SLOW_MPS) & moving, min_frames)
    # Barely driving: turning on the spot to face the object, or pressing into it. Where a
    # demonstrator's approach hands over to its move to contact (no keypoint marks it).
    crawl = debounce((sig.robot_speed[:, j] < CRAWL_MPS) & moving, min_frames)
    near = sig.near[:, j, :].any(axis=1) if sig.near.shape[2] else None
    # An object giving under a push, or ceasing to, changes what every robot about it
    # does, as a behaviour trigger would (a slow turn's start makes none).
    giving = list(sig.object_giving.T)
    for series in (moving, backward, slow, crawl, near, *giving):
        if series is None:
            continue
        cuts.update(int(f) for f in np.flatnonzero(np.diff(series.astype(np.int8))) + 1)
    ordered = sorted(cuts)
    merged = [ordered[0]]
    for c in ordered[1:]:
        if c - merged[-1] >= min_frames or c == sig.frame_count:
            merged.append(c)
    if len(merged) >= 2 and merged[-1] - merged[-2] < min_frames and len(merged) > 2:
        del merged[-2]
    return merged


def _target(sig: Signals, j: int, a: int, b: int) -> int | None:
    n_o = sig.gap.shape[2]
    if n_o == 0:
        return None
    contact = sig.contact[a:b, j, :].sum(axis=0)
    if contact.max() > 0:
        return int(np.argmax(contact))
    gaps = sig.gap[a:b, j, :]
    visible = sig.object_visible[a:b, :]
    # Moving away from the object it last touched (a retreat) is about that object, even
    # when the next object is already nearer.
    horizon = max(0, a - int(CONTEXT_S * sig.fps))
    touched = np.flatnonzero(sig.contact[horizon:a, j, :].any(axis=0))
    if len(touched):
        last = max(touched, key=lambda k: np.flatnonzero(sig.contact[horizon:a, j, k])[-1])
        g = gaps[:, last]
        if np.isfinite(g[[0, -1]]).all() and g[-1] > g[0]:
            return int(last)
    end_gap = np.where(visible[-1], gaps[-1], np.inf)
    return int(np.argmin(end_gap)) if np.isfinite(end_gap).any() else None


def segment_features(sig: Signals, j: int, a: int, b: int, target: int | None) -> tuple[float, ...]:
    """The feature vector of robot ``j`` over frames ``a..b`` about object ``target``."""
    fps = sig.fps
    xy = sig.robot_xy[a:b, j]
    step = np.hypot(*np.diff(xy, axis=0).T) if b - a > 1 else np.zeros(1)
    moving = sig.robot_moving[a:b, j]
    fwd = sig.robot_forward[a:b, j]
    values: dict[str, float] = {
        "moving_frac": float(moving.mean()),
        "path_m": float(step.sum()),
        "net_shift_m": float(np.hypot(*(xy[-1] - xy[0]))),
        "mean_speed_mps": float(sig.robot_speed[a:b, j].mean()),
        "backward_frac": float(((fwd < -0.01) & moving).mean()),
        "duration_s": (b - a) / fps,
        "robot_near_end": float(sig.robot_near[b - 1, j].any())
        if sig.robot_near.shape[1] > 1
        else 0.0,
    }
    if target is None:
        values.update(
            contact_start=0.0,
            contact_end=0.0,
            contact_frac=0.0,
            near_start=0.0,
            near_end=0.0,
            near_frac=0.0,
            gap_start_m=1.0,
            gap_end_m=1.0,
            gap_delta_m=0.0,
            gap_mean_m=1.0,
            gap_max_m=1.0,
            object_moving_frac=0.0,
            object_turn_rad=0.0,
            object_shift_m=0.0,
            object_moves_alone=0.0,
            pushed_by_other_frac=0.0,
            toward_object_mps=0.0,
            target_appeared=0.0,
            since_contact_s=CONTEXT_S,
            until_contact_s=CONTEXT_S,
        )
    else:
        k = target
        gap = sig.gap[a:b, j, k]
        gap = np.where(np.isfinite(gap), gap, 1.0)
        contact = sig.contact[a:b, j, k]
        near = sig.near[a:b, j, k]
        om = sig.object_giving[a:b, k]
        touched_by_any = sig.contact[a:b, :, k].any(axis=1)
        th = sig.object_theta[a:b, k]
        turn = float(abs(th[-1] - th[0])) if np.isfinite(th[[0, -1]]).all() else 0.0
        vis = sig.object_visible[:b, k]
        values.update(
            contact_start=float(contact[0]),
            contact_end=float(contact[-1]),
            contact_frac=float(contact.mean()),
            near_start=float(near[0]),
            near_end=float(near[-1]),
            near_frac=float(near.mean()),
            gap_start_m=float(min(gap[0], 1.0)),
            gap_end_m=float(min(gap[-1], 1.0)),
            gap_delta_m=float(np.clip(gap[-1] - gap[0], -1, 1)),
            # Pushing along at a few millimetres is still pushing; closing in is not.
            gap_mean_m=float(min(gap.mean(), 1.0)),
            gap_max_m=float(min(gap.max(), 1.0)),
            object_moving_frac=float(om.mean()),
            object_turn_rad=turn,
            object_shift_m=float(np.hypot(*(sig.object_xy[b - 1, k] - sig.object_xy[a, k]))),
            object_moves_alone=float((om & ~touched_by_any).mean()),
            # A partner pushing the object this robot trails (moving to contact), not a
            # leader driving off by itself (followed: an approach).
            pushed_by_other_frac=float((om & touched_by_any & ~contact).mean()),
            # Closing in or backing off: a retreat drives away from its object even when a
            # pushed object runs away from a robot that follows it.
            toward_object_mps=_toward(sig, j, k, a, b),
            target_appeared=float(
                bool(vis.any()) and not bool(vis[: max(1, int(fps * 0.2))].any())
            ),
            # Offline context: a retreat follows a contact with its object, an approach precedes one.
            since_contact_s=_time_to_contact(sig.contact[:a, j, k][::-1], fps),
            until_contact_s=_time_to_contact(sig.contact[b:, j, k], fps),
        )
    return tuple(values[name] for name in FEATURES)


def _toward(sig: Signals, j: int, k: int, a: int, b: int) -> float:
    """Mean speed (m/s) of robot ``j`` towards object ``k``'s centre over frames ``a..b``."""
    vel = sig.robot_velocity[a:b, j]
    to_obj = sig.object_xy[a:b, k] - sig.robot_xy[a:b, j]
    unit = to_obj / np.maximum(np.hypot(*to_obj.T), 1e-6)[:, None]
    return float(np.mean(np.sum(vel * unit, axis=1)))


def _time_to_contact(contact: np.ndarray, fps: float) -> float:
    """Seconds to the first True of ``contact`` (capped at the context horizon)."""
    hits = np.flatnonzero(contact[: int(CONTEXT_S * fps)])
    return float(hits[0] / fps) if len(hits) else CONTEXT_S


def robot_segments(
    sig: Signals, keypoints: list[DemoKeypoint], min_frames: int
) -> list[RobotSegment]:
    """Every robot's timeline cut into unlabelled pieces, in (robot, frame) order."""
    out: list[RobotSegment] = []
    for j, rid in enumerate(sig.robot_ids):
        cuts = _cuts_for(sig, j, keypoints, min_frames)
        for a, b in itertools.pairwise(cuts):
            if b <= a:
                continue
            target = _target(sig, j, a, b)
            out.append(RobotSegment(rid, a, b, target, segment_features(sig, j, a, b, target)))
    return out


def merge_labelled(pieces: list[RobotSegment], sig: Signals) -> list[RobotSegment]:
    """Join consecutive pieces of one robot that share label and target; recompute features."""
    out: list[RobotSegment] = []
    for piece in pieces:
        last = out[-1] if out else None
        if (
            last is not None
            and last.robot == piece.robot
            and last.label == piece.label
            and (last.target == piece.target or piece.label == "idle")
            and last.end == piece.start
        ):
            out[-1] = replace(last, end=piece.end)
        else:
            out.append(piece)
    j_of = {rid: j for j, rid in enumerate(sig.robot_ids)}
    return [
        replace(s, features=segment_features(sig, j_of[s.robot], s.start, s.end, s.target))
        for s in out
    ]


def majority_label(labels: list[str | None], start: int, end: int) -> str:
    """The most frequent ground-truth label over ``start..end`` (``None`` counts as idle)."""
    window = ["idle" if x is None else x for x in labels[start:end]]
    if not window:
        return "idle"
    values, counts = np.unique(window, return_counts=True)
    return str(values[int(np.argmax(counts))])


# A quarter or half turn is what a person turning an object means: a turn within 17 degrees
# of a multiple of 90 is that multiple (a half turn measured at 166 degrees is a half turn:
# the pushers' last push and the box's coasting apart); else the 15-degree grid applies.
COARSE_TURN_STEP_RAD = math.pi / 2
COARSE_TURN_WITHIN_RAD = 0.3


def turn_snapped(
    angle_rad: float, step_rad: float = math.pi / 12, within_rad: float = 0.12
) -> float:
    """A demonstrated turn, snapped to the nearest multiple of 90 degrees when within 17
    degrees of one, else of 15 degrees when close to one, else as measured."""
    coarse = round(angle_rad / COARSE_TURN_STEP_RAD) * COARSE_TURN_STEP_RAD
    if abs(coarse - angle_rad) <= COARSE_TURN_WITHIN_RAD:
        return coarse
    snapped = round(angle_rad / step_rad) * step_rad
    return snapped if abs(snapped - angle_rad) <= within_rad else angle_rad
