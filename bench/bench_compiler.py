"""The compiler against ground truth: keypoint F1 and segment-label accuracy.

Records demos of all five tasks with seeds never used in development or classifier
training (from 5000 up; a demonstration whose task failed is skipped and listed), compiles each with ``compile_video`` (pixels only), and scores it
against the demo's ``.truth.json``. Run twice: with the generator's default camera effects
and with the effects turned up. Writes ``bench/results/compiler.json``.

    python bench/bench_compiler.py [--per-task 4]
    python bench/bench_compiler.py --videos demos/*.mp4 [--classifier DIR]   # quick scoring

Keypoints scored: object-robot contact begin/end, matched by robot, object and event within
3 frames. The simulator's contacts are first put through the compiler's own minimum-duration
rule (``min_event_frames``): a bounce of a frame or two while pushing is not an interaction.
Segment labels scored: each compiled robot segment against the ground-truth skill that
fills most of its frames; frames: per-frame agreement over every robot's timeline.

Targets (issue 4): keypoints F1 >= 0.95 within 3 frames (>= 0.9 with heavy effects);
segment skill labels >= 97 % correct.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from lfdc.compiler.compile import CompileResult, compile_video
from lfdc.compiler.labelled import frame_labels
from lfdc.compiler.signals import debounce
from lfdc.dsl.header import CompileSettings
from lfdc.errors import LfdcError
from lfdc.runtime.demonstrators import DEMONSTRATORS, record_demo
from lfdc.runtime.groundtruth import DemoGroundTruth, truth_path_for
from lfdc.runtime.scene import EffectsSpec

RESULTS = Path(__file__).resolve().parent / "results" / "compiler.json"
TOLERANCE_FRAMES = 3
HEAVY = {"noise_sigma": 8.0, "blur_sigma_px": 1.2, "lighting_gradient": 0.4, "tilt_px": 4.0}


def object_map(result: CompileResult, truth: DemoGroundTruth) -> dict[int, str]:
    """Compiled object index -> ground-truth object id (nearest at the first common frame)."""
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
            out[k] = best.id
    return out


def keypoint_scores(result: CompileResult, truth: DemoGroundTruth) -> tuple[int, int, int]:
    """(true positives, false positives, false negatives) of object-robot contact keypoints."""
    objects = object_map(result, truth)
    found = []
    for kp in result.keypoints:
        if kp.type != "object_robot":
            continue
        robot = kp.robots[0]
        k = next(int(p.split(":")[1]) for p in kp.participants if p.startswith("object:"))
        found.append((kp.frame, kp.event, f"robot:{robot}", objects.get(k)))
    wanted = wanted_keypoints(truth)
    matched = set()
    tp = 0
    for frame, event, robot, obj in found:
        hit = next(
            (
                i
                for i, w in enumerate(wanted)
                if i not in matched
                and w[1:] == (event, robot, obj)
                and abs(w[0] - frame) <= TOLERANCE_FRAMES
            ),
            None,
        )
        if hit is not None:
            matched.add(hit)
            tp += 1
    return tp, len(found) - tp, len(wanted) - tp


def wanted_keypoints(truth: DemoGroundTruth) -> list[tuple[int, str, str, str]]:
    """The object-robot contact keypoints a perfect compiler would find in this demo."""
    events = []
    for ev in truth.contacts:
        if ev.kind == "object_robot":
            robot, obj = (ev.a, ev.b) if ev.a.startswith("robot:") else (ev.b, ev.a)
            events.append((ev.frame, ev.event, robot, obj))
    return _debounced(events, truth.frame_count, CompileSettings().min_event_frames)


def _debounced(
    events: list[tuple[int, str, str, str]], frame_count: int, min_frames: int
) -> list[tuple[int, str, str, str]]:
    """Ground-truth contacts under the compiler's own rule: runs shorter than ``min_frames``
    (a bounce while pushing, a graze) are not interactions. Same debounce, same threshold."""
    by_pair: dict[tuple[str, str], list[tuple[int, str]]] = {}
    for frame, event, robot, obj in sorted(events):
        by_pair.setdefault((robot, obj), []).append((frame, event))
    out = []
    for (robot, obj), evs in by_pair.items():
        mask = np.zeros(frame_count, dtype=bool)
        state, last = False, 0
        for frame, event in evs:
            mask[last:frame] = state
            state, last = event == "begin", frame
        mask[last:] = state
        mask = debounce(mask, min_frames)
        for frame in np.flatnonzero(np.diff(mask.astype(np.int8))) + 1:
            out.append((int(frame), "begin" if mask[frame] else "end", robot, obj))
        if mask[0]:
            out.append((0, "begin", robot, obj))
    return out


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


def run(per_task: int, effects: dict | None, tmp: Path) -> dict:
    totals = np.zeros(7, dtype=np.int64)
    per_demo: list[dict] = []
    skipped: list[dict] = []
    for task in DEMONSTRATORS:
        done, seed = 0, 4999
        while done < per_task:
            seed += 1
            video = tmp / f"{task}_{seed}{'_heavy' if effects else ''}.mp4"
            spec = EffectsSpec(seed=seed, **effects) if effects else None
            record_demo(task, seed, None, video, effects=spec)
            truth = DemoGroundTruth.load(truth_path_for(video))
            if not truth.success:  # a demonstration that failed demonstrates nothing
                skipped.append({"task": task, "seed": seed})
                print(f"  {task:17s} seed {seed}: the demonstration failed; next seed")
                continue
            done += 1
            start = time.perf_counter()
            try:
                result = compile_video(video)
            except LfdcError as exc:  # counted, not hidden: every wanted keypoint is missed
                print(f"  {task:17s} seed {seed}: compile failed: {exc}")
                wanted = len(wanted_keypoints(truth))
                frames = truth.frame_count * len(truth.robots)
                totals += [0, 0, wanted, 0, 0, 0, frames]
                per_demo.append({"task": task, "seed": seed, "compile_error": str(exc)})
                continue
            seconds = time.perf_counter() - start
            tp, fp, fn = keypoint_scores(result, truth)
            so, sn, fo, fn_ = label_scores(result, truth)
            totals += [tp, fp, fn, so, sn, fo, fn_]
            per_demo.append(
                {
                    "task": task,
                    "seed": seed,
                    "frames": truth.frame_count,
                    "compile_s": round(seconds, 2),
                    "keypoints_tp_fp_fn": [tp, fp, fn],
                    "segments_right": [so, sn],
                    "frames_right": [fo, fn_],
                }
            )
            print(
                f"  {task:17s} seed {seed}: keypoints tp {tp} fp {fp} fn {fn}; segments {so}/{sn}; frames {fo / fn_:.3f}"
            )
    tp, fp, fn, so, sn, fo, fn_ = (int(v) for v in totals)
    precision = tp / max(tp + fp, 1)
    recall = tp / max(tp + fn, 1)
    return {
        "demos": len(per_demo),
        "keypoint_precision": round(precision, 4),
        "keypoint_recall": round(recall, 4),
        "keypoint_f1": round(2 * precision * recall / max(precision + recall, 1e-9), 4),
        "segment_label_accuracy": round(so / max(sn, 1), 4),
        "frame_label_accuracy": round(fo / max(fn_, 1), 4),
        "per_demo": per_demo,
        "failed_demonstrations_skipped": skipped,
    }


def score_videos(videos: list[Path], classifier: Path | None) -> None:
    """Score already recorded demos (each with its .truth.json): a quick loop for tuning."""
    from lfdc.compiler import classifier as clf

    model = clf.load(classifier) if classifier else None
    totals = np.zeros(7, dtype=np.int64)
    for video in videos:
        truth = DemoGroundTruth.load(truth_path_for(video))
        result = compile_video(video, classifier=model)
        kp, labels = keypoint_scores(result, truth), label_scores(result, truth)
        totals += [*kp, *labels]
        print(
            f"{video.name}: keypoints tp/fp/fn {kp}; segments {labels[0]}/{labels[1]}; frames {labels[2] / labels[3]:.3f}"
        )
    tp, fp, fn, so, sn, fo, fn_ = (int(v) for v in totals)
    p, r = tp / max(tp + fp, 1), tp / max(tp + fn, 1)
    print(
        f"keypoint F1 {2 * p * r / max(p + r, 1e-9):.3f}, segments {so / max(sn, 1):.3f}, frames {fo / max(fn_, 1):.3f}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--per-task", type=int, default=4)
    parser.add_argument(
        "--videos", nargs="+", type=Path, help="only score these recorded demos (no results file)"
    )
    parser.add_argument(
        "--classifier", type=Path, help="classifier folder (default: the library's)"
    )
    args = parser.parse_args()
    if args.videos:
        score_videos(args.videos, args.classifier)
        return
    results: dict[str, object] = {
        "machine": platform.platform(),
        "tolerance_frames": TOLERANCE_FRAMES,
    }
    with tempfile.TemporaryDirectory() as tmp:
        for name, effects in (("default_effects", None), ("heavy_effects", HEAVY)):
            print(name)
            results[name] = run(args.per_task, effects, Path(tmp))
            r = results[name]
            print(
                f"{name}: keypoint F1 {r['keypoint_f1']}, segment labels {r['segment_label_accuracy']}, frames {r['frame_label_accuracy']}"
            )
    RESULTS.parent.mkdir(exist_ok=True)
    RESULTS.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
