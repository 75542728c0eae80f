"""The compiler against ground truth: keypoint F1 and segment-label accuracy.

Records demos of all five tasks with seeds never used in development or classifier
training (from 9400 up; a demonstration whose task failed is skipped and listed), compiles
each with ``compile_video`` (pixels only), and scores it against the demo's
``.truth.json``. Run twice: with the generator's default camera effects and with the
effects turned up (``EffectsSpec.strong``: noise, blur, uneven light, tilt), without and
with a hand sweeping across the table. Writes ``bench/results/compiler.json``.

    python bench/bench_compiler.py [--per-task 8] [--first-seed 9400] [--jobs 2] [--results F]
    python bench/bench_compiler.py --videos demos/*.mp4 [--classifier DIR]   # quick scoring

Keypoints: every kind the compiler emits (object-robot contact, object-object contact and
zone entry, robot-robot proximity, behaviour triggers), matched by kind, event and
participants within 3 frames. The reference is what the compiler's own rules (hysteresis,
minimum durations) make of the simulator's true poses (``perfect_tracks``), so the score
measures what seeing through a camera costs. ``keypoint_f1`` is the object-robot contact
score; ``physics_contact_f1`` scores the same keypoints against the physics engine's
collision arbiters instead, which make and break at sub-millimetre gaps while pushing.
Segment labels: each compiled robot segment against the ground-truth skill that fills
most of its frames; frames: per-frame agreement over every robot's timeline.

Tracking: robot position and heading RMS, robot frames tracked, object position RMS, all
against the true poses of the same demos.

Targets (issue 4): robot RMS <= 5 mm, heading <= 2 deg, objects <= 5 mm, robots tracked in
>= 99 % of frames (>= 95 % with heavy effects and the hand); keypoints F1 >= 0.95 within 3
frames (>= 0.9 with heavy effects and the hand); segment skill labels >= 97 % correct.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from machine import write_results

from lfdc.compiler.compile import CompileResult, compile_tracks, compile_video
from lfdc.compiler.keypoints import DemoKeypoint, find_keypoints
from lfdc.compiler.labelled import frame_labels, perfect_tracks, tracks_for
from lfdc.compiler.signals import compute_signals, debounce
from lfdc.dsl.header import CompileSettings
from lfdc.errors import LfdcError
from lfdc.sim.demonstrators.record import record_demo
from lfdc.sim.families import FAMILIES
from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for
from lfdc.sim.scene import EffectsSpec

RESULTS = Path(__file__).resolve().parent / "results" / "compiler.json"
TOLERANCE_FRAMES = 3
FIRST_SEED = 9400
KEYPOINT_TYPES = ("object_robot", "object_object", "robot_robot", "behaviour_trigger")


Ref = tuple[int, str, str, frozenset[str]]  # frame, type, event, participants (truth names)


def object_map(result: CompileResult, truth: DemoGroundTruth) -> dict[str, str]:
    """Compiled ``object:k`` / ``zone:z`` -> ground-truth id (nearest where first seen)."""
    sig = result.signals
    out = {}
    for k in range(len(sig.object_index)):
        f = int(np.argmax(sig.object_visible[:, k]))
        xy = sig.object_xy[f, k]
        best = min(
            (o for o in truth.objects if o.visible[f]),
            key=lambda o: (o.x[f] - xy[0]) ** 2 + (o.y[f] - xy[1]) ** 2,
            default=None,
        )
        if best is not None:
            out[f"object:{k}"] = best.id
    for z, zone in enumerate(result.tracks.zones):
        zx, zy = float(np.nanmedian(zone.x)), float(np.nanmedian(zone.y))
        best = min(truth.zones, key=lambda t: (t.x - zx) ** 2 + (t.y - zy) ** 2, default=None)
        if best is not None:
            out[f"zone:{z}"] = best.id
    return out


def _named(keypoints: list[DemoKeypoint], names: dict[str, str]) -> list[Ref]:
    return [
        (kp.frame, kp.type, kp.event, frozenset(names.get(p, p) for p in kp.participants))
        for kp in keypoints
    ]


def reference_keypoints(truth: DemoGroundTruth) -> list[Ref]:
    """The keypoints a flawless tracker would give: the compiler's own signal and keypoint
    rules (hysteresis, minimum durations) applied to the simulator's true poses."""
    sig = compute_signals(perfect_tracks(truth), CompileSettings())
    names = {f"object:{k}": o.id for k, o in enumerate(truth.objects)}
    names |= {f"zone:{z}": zone.id for z, zone in enumerate(truth.zones)}
    return _named(find_keypoints(sig), names)


def physics_contacts(truth: DemoGroundTruth) -> list[Ref]:
    """The simulator's own object-robot contacts (collision arbiters), minus bounces shorter
    than ``min_event_frames``. Reported beside the main score: pushing makes and breaks
    these at sub-millimetre gaps, below what a camera (or the compiler's hysteresis) resolves."""
    by_pair: dict[frozenset[str], list[tuple[int, str]]] = {}
    for ev in sorted(truth.contacts, key=lambda e: e.frame):
        if ev.kind == "object_robot":
            by_pair.setdefault(frozenset((ev.a, ev.b)), []).append((ev.frame, ev.event))
    out: list[Ref] = []
    for pair, evs in by_pair.items():
        mask = np.zeros(truth.frame_count, dtype=bool)
        state, last = False, 0
        for frame, event in evs:
            mask[last:frame] = state
            state, last = event == "begin", frame
        mask[last:] = state
        mask = debounce(mask, CompileSettings().min_event_frames)
        for frame in np.flatnonzero(np.diff(mask.astype(np.int8))) + 1:
            out.append((int(frame), "object_robot", "begin" if mask[frame] else "end", pair))
        if mask[0]:
            out.append((0, "object_robot", "begin", pair))
    return out


def match(found: list[Ref], wanted: list[Ref]) -> tuple[int, int, int]:
    """(true positives, false positives, false negatives): same type, event and
    participants within ``TOLERANCE_FRAMES``, each wanted keypoint matched at most once."""
    free = sorted(wanted)
    tp = 0
    for frame, *key in sorted(found):
        hit = next(
            (
                i
                for i, w in enumerate(free)
                if list(w[1:]) == key and abs(w[0] - frame) <= TOLERANCE_FRAMES
            ),
            None,
        )
        if hit is not None:
            del free[hit]
            tp += 1
    return tp, len(found) - tp, len(free)


def keypoint_scores(
    result: CompileResult, truth: DemoGroundTruth
) -> dict[str, tuple[int, int, int]]:
    """(tp, fp, fn) per keypoint type against the reference, plus ``physics_contact``:
    object-robot contacts against the simulator's arbiters."""
    found = _named(result.keypoints, object_map(result, truth))
    wanted = reference_keypoints(truth)
    scores = {
        kind: match([f for f in found if f[1] == kind], [w for w in wanted if w[1] == kind])
        for kind in KEYPOINT_TYPES
    }
    scores["physics_contact"] = match(
        [f for f in found if f[1] == "object_robot"], physics_contacts(truth)
    )
    return scores


def label_scores(result: CompileResult, truth: DemoGroundTruth) -> tuple[int, int, int, int]:
    """(segments right, segments, frames right, frames) over every robot's timeline."""
    seg_ok = seg_n = fr_ok = fr_n = 0
    for rid in result.signals.robot_ids:
        gt = ["idle" if x is None else x for x in frame_labels(truth, rid, truth.frame_count)]
        pred = ["idle"] * truth.frame_count
        for s in result.segments:
            if s.robot != rid:
                continue
            pred[s.start : s.end] = [s.label] * (s.end - s.start)
            values, counts = np.unique(gt[s.start : s.end], return_counts=True)
            seg_ok += int(values[int(np.argmax(counts))] == s.label)
            seg_n += 1
        fr_ok += sum(g == p for g, p in zip(gt, pred, strict=True))
        fr_n += len(gt)
    return seg_ok, seg_n, fr_ok, fr_n


# Sums over every demo: robot position and heading squared errors and their frame count,
# robot frames, robot frames tracked, object position squared errors and their frame count.
TRACKING_FIELDS = (
    "robot_sq_m2",
    "heading_sq_rad2",
    "robot_err_n",
    "robot_frames",
    "robot_tracked",
    "object_sq_m2",
    "object_err_n",
    "heading_seen_sq_rad2",
    "robot_seen_n",
)


def tracking_scores(result: CompileResult, truth: DemoGroundTruth) -> np.ndarray:
    """The tracks against the simulator's true poses (see :data:`TRACKING_FIELDS`). A robot
    never tracked counts as untracked in every frame; each true object is compared with the
    compiled track of its colour that overlaps it most."""
    out = np.zeros(len(TRACKING_FIELDS))
    tracks = result.tracks
    for r in truth.robots:
        out[3] += truth.frame_count
        try:
            t = tracks.robot(r.id)
        except KeyError:
            continue
        v = t.valid
        out[0] += float(
            np.sum((t.x[v] - np.asarray(r.x)[v]) ** 2 + (t.y[v] - np.asarray(r.y)[v]) ** 2)
        )
        heading_sq = np.angle(np.exp(1j * (t.theta - np.asarray(r.theta)))) ** 2
        out[1] += float(np.sum(heading_sq[v]))
        out[2] += int(v.sum())
        out[4] += int(v.sum())
        out[7] += float(np.sum(heading_sq[t.observed]))
        out[8] += int(t.observed.sum())
    for o in truth.objects:
        seen = np.asarray(o.visible)
        tracked = [c for c in tracks.objects if c.kind != "zone" and c.colour == o.colour]
        if not tracked:
            continue
        best = max(tracked, key=lambda c: int((c.valid & seen).sum()))
        v = best.valid & seen
        out[5] += float(
            np.sum((best.x[v] - np.asarray(o.x)[v]) ** 2 + (best.y[v] - np.asarray(o.y)[v]) ** 2)
        )
        out[6] += int(v.sum())
    return out


def _rms_deg(sum_sq: float, n: float) -> float:
    return round(float(np.degrees(np.sqrt(max(sum_sq, 0.0) / max(n, 1)))), 3)


def f1(tp: int, fp: int, fn: int) -> float:
    return round(2 * tp / max(2 * tp + fp + fn, 1), 4)


class Tally:
    """Running totals of keypoint matches (per type) and label agreement."""

    def __init__(self) -> None:
        self.keypoints: dict[str, np.ndarray] = {}
        self.labels = np.zeros(4, dtype=np.int64)  # segments right, segments, frames right, frames
        self.tracking = np.zeros(len(TRACKING_FIELDS))

    def add(
        self,
        keypoints: dict[str, tuple[int, int, int]],
        labels: tuple[int, ...],
        tracking: np.ndarray | None = None,
    ) -> None:
        for kind, counts in keypoints.items():
            self.keypoints.setdefault(kind, np.zeros(3, dtype=np.int64))
            self.keypoints[kind] += counts
        self.labels += labels
        if tracking is not None:
            self.tracking += tracking

    def summary(self) -> dict[str, object]:
        kp = {k: [int(v) for v in c] for k, c in self.keypoints.items()}
        every = np.sum([c for k, c in self.keypoints.items() if k != "physics_contact"], axis=0)
        so, sn, fo, fn = (int(v) for v in self.labels)
        return {
            "keypoint_f1": f1(*kp.get("object_robot", [0, 0, 0])),
            "keypoint_f1_all_types": f1(*(int(v) for v in every)) if kp else 0.0,
            "keypoint_f1_by_type": {k: f1(*c) for k, c in kp.items() if k != "physics_contact"},
            "keypoints_tp_fp_fn_by_type": kp,
            "physics_contact_f1": f1(*kp.get("physics_contact", [0, 0, 0])),
            "segment_label_accuracy": round(so / max(sn, 1), 4),
            "frame_label_accuracy": round(fo / max(fn, 1), 4),
            **self._tracking_summary(),
        }

    def _tracking_summary(self) -> dict[str, float]:
        rsq, hsq, rn, frames, tracked, osq, on, seen_sq, seen_n = self.tracking
        if frames == 0:
            return {}
        return {
            "robot_pos_rms_mm": round(1000 * float(np.sqrt(rsq / max(rn, 1))), 3),
            "robot_heading_rms_deg": _rms_deg(hsq, rn),
            # Split: frames with the marker seen, and frames bridged across a hide (a hand
            # over the robot), where the heading is the bridge's guess.
            "robot_heading_rms_deg_seen": _rms_deg(seen_sq, seen_n),
            "robot_heading_rms_deg_bridged": _rms_deg(hsq - seen_sq, rn - seen_n),
            "robot_frames_tracked": round(float(tracked / frames), 4),
            "object_pos_rms_mm": round(1000 * float(np.sqrt(osq / max(on, 1))), 3),
        }


# The cameras the compiler is measured through: default effects; a poor camera; the poor
# camera with a hand sweeping across the table (the heavy case).
CAMERAS = ("default_effects", "heavy_effects", "heavy_effects_with_hand")


def camera_effects(camera: str, seed: int) -> EffectsSpec | None:
    if camera == "default_effects":
        return None
    return EffectsSpec.strong(seed, hand=camera == "heavy_effects_with_hand")


def run(per_task: int, camera: str, tmp: Path, first_seed: int) -> dict:
    tally = Tally()
    per_demo: list[dict] = []
    skipped: list[dict] = []
    for task in FAMILIES.names():
        done, seed = 0, first_seed - 1
        while done < per_task:
            seed += 1
            video = tmp / f"{task}_{seed}_{camera}.mp4"
            record_demo(task, seed, None, video, effects=camera_effects(camera, seed))
            truth = DemoGroundTruth.load(truth_path_for(video))
            if not truth.success:  # a demonstration that failed demonstrates nothing
                skipped.append({"task": task, "seed": seed})
                print(f"  {camera} {task:17s} seed {seed}: the demonstration failed; next seed")
                continue
            done += 1
            start = time.perf_counter()
            try:
                result = compile_video(video)
            except LfdcError as exc:  # counted, not hidden: every reference keypoint is missed
                print(f"  {camera} {task:17s} seed {seed}: compile failed: {exc}")
                missed: dict[str, tuple[int, int, int]] = {}
                for ref in reference_keypoints(truth):
                    missed[ref[1]] = (0, 0, missed.get(ref[1], (0, 0, 0))[2] + 1)
                untracked = np.zeros(len(TRACKING_FIELDS))
                untracked[3] = truth.frame_count * len(truth.robots)
                tally.add(missed, (0, 0, 0, truth.frame_count * len(truth.robots)), untracked)
                per_demo.append({"task": task, "seed": seed, "compile_error": str(exc)})
                continue
            seconds = time.perf_counter() - start
            kp, labels = keypoint_scores(result, truth), label_scores(result, truth)
            tally.add(kp, labels, tracking_scores(result, truth))
            per_demo.append(
                {
                    "task": task,
                    "seed": seed,
                    "frames": truth.frame_count,
                    "compile_s": round(seconds, 2),
                    "keypoints_tp_fp_fn": {k: list(v) for k, v in kp.items()},
                    "segments_right": list(labels[:2]),
                    "frames_right": list(labels[2:]),
                }
            )
            print(f"  {camera} {task:17s} seed {seed}: {_line(kp, labels)}", flush=True)
    return {
        "demos": len(per_demo),
        **tally.summary(),
        "per_demo": per_demo,
        "failed_demonstrations_skipped": skipped,
    }


def _line(kp: dict[str, tuple[int, int, int]], labels: tuple[int, ...]) -> str:
    contact = kp["object_robot"]
    wrong = sum(v[1] + v[2] for k, v in kp.items() if k != "physics_contact")
    return (
        f"contacts tp/fp/fn {contact}, all keypoints {wrong} wrong; "
        f"segments {labels[0]}/{labels[1]}; frames {labels[2] / max(labels[3], 1):.3f}"
    )


def score_videos(videos: list[Path], classifier: Path | None) -> None:
    """Score already recorded demos (each with its .truth.json): a quick loop for tuning."""
    from lfdc.compiler import classifier as clf

    model = clf.load(classifier) if classifier else None
    tally = Tally()
    for video in videos:
        truth = DemoGroundTruth.load(truth_path_for(video))
        if not truth.success:
            print(f"{video.name}: the demonstration failed; skipped")
            continue
        result = compile_tracks(tracks_for(video), video=video, classifier=model)
        kp, labels = keypoint_scores(result, truth), label_scores(result, truth)
        tally.add(kp, labels, tracking_scores(result, truth))
        print(f"{video.name}: {_line(kp, labels)}")
    print(json.dumps(tally.summary(), indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-task", type=int, default=8)
    parser.add_argument(
        "--first-seed", type=int, default=FIRST_SEED, help="demo seeds count up from here"
    )
    parser.add_argument(
        "--videos", nargs="+", type=Path, help="only score these recorded demos (no results file)"
    )
    parser.add_argument(
        "--classifier", type=Path, help="classifier folder (default: the library's)"
    )
    parser.add_argument("--jobs", type=int, default=2, help="processes (one camera each)")
    parser.add_argument("--results", type=Path, default=RESULTS, help="results file to write")
    args = parser.parse_args()
    if args.videos:
        score_videos(args.videos, args.classifier)
        return
    results: dict[str, object] = {
        "tolerance_frames": TOLERANCE_FRAMES,
        "first_seed": args.first_seed,
    }
    with tempfile.TemporaryDirectory() as tmp, ProcessPoolExecutor(args.jobs) as pool:
        # The cameras record and compile in separate processes.
        runs = {
            name: pool.submit(run, args.per_task, name, Path(tmp), args.first_seed)
            for name in CAMERAS
        }
        for name, job in runs.items():
            results[name] = r = job.result()
            print(
                f"{name}: contact keypoint F1 {r['keypoint_f1']} (all types {r['keypoint_f1_all_types']}), "
                f"segment labels {r['segment_label_accuracy']}, frames {r['frame_label_accuracy']}"
            )
    write_results(args.results, results)
    print(f"wrote {args.results}")


if __name__ == "__main__":
    main()
