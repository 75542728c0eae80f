"""Goal classifier C(I) benchmark: trained on recorded demos, scored on demos it never saw.

Per task (object transport, object rotate): record training demos and held-out demos with
the real recorder from seeds never used in development (20000+ and 21000+), compile each
through the compiler (pixels only), train ``train_goal_classifier`` and score every labelled
frame of the held-out demos (plus rendered hard negatives of them) at the chosen threshold.
Also times one reward call (crop + CNN) on a rendered frame. Writes
``bench/results/goal_classifier.json``.

    python bench/bench_goal_classifier.py [--train-demos 50] [--heldout-demos 10]

Targets (issue 18): >= 95 % accuracy and <= 2 % false positives on frames of unseen demos.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from machine import write_results

TASKS = ("object_transport", "object_rotate")
TRAIN_SEED, HELDOUT_SEED = 20000, 21000
TASK_SEED_STEP = 500  # rotate's seeds start this far after transport's
TARGET_ACCURACY, TARGET_FP = 0.95, 0.02
TIMING_CALLS = 200
HALF_TURN_RAD = round(math.pi, 5)  # the rotate family's goal, as a compiled file writes it


def record(task: str, first_seed: int, count: int, out: Path) -> list[Path]:
    """``count`` demos from consecutive seeds (a botched one is kept: the pixels judge it)."""
    from lfdc.sim.demonstrators.record import record_demo

    paths = []
    for seed in range(first_seed, first_seed + count):
        path = out / f"{task}_{seed:05d}.mp4"
        if not path.exists():
            record_demo(task, seed, None, path)
        paths.append(path)
    return paths


def heldout_scores(clf: Any, demos: list[Any], seed: int) -> dict[str, Any]:
    """Every unambiguous frame of the held-out demos, plus rendered hard negatives."""
    from lfdc.skills_lib.learned.goal_data import SampleCounts, build_dataset
    from lfdc.skills_lib.learned.goal_training import evaluate

    every = SampleCounts(goal_frames=10**6, near_frames=10**6, early_frames=10**6, rendered=48)
    data = build_dataset(demos, clf.half_extent_m, clf.size_px, seed, every)
    return evaluate(clf, data)


def reward_call_ms(clf: Any, task: str) -> dict[str, float]:
    """Median time of one ``goal_probability`` on a freshly rendered frame (and crop alone)."""
    from lfdc.sim.camera import OverheadCamera
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.world import World

    scene = generate_scene(task, HELDOUT_SEED + 999)
    cam = OverheadCamera(scene.camera, scene.table)
    state = World(scene).state()
    frame, h = cam.render(state), cam.homography_table_to_pixel
    o = scene.objects[0]
    centre = (scene.zones[0].x, scene.zones[0].y) if scene.zones else (o.x, o.y)
    view = clf.view(centre, 0.0 if scene.zones else o.theta)
    total, crop = [], []
    for _ in range(TIMING_CALLS):
        t0 = time.perf_counter()
        view.crop(frame, h)
        t1 = time.perf_counter()
        clf.goal_probability(frame, h, view)
        t2 = time.perf_counter()
        crop.append(t1 - t0)
        total.append(t2 - t1)
    return {
        "goal_probability_ms_median": round(1e3 * float(np.median(total)), 3),
        "goal_probability_ms_p90": round(1e3 * float(np.percentile(total, 90)), 3),
        "crop_ms_median": round(1e3 * float(np.median(crop)), 3),
        "render_ms_note": "the frame is rendered once; rendering is the env's cost, not C's",
    }


def task_file(graph: Any, task: str) -> tuple[Any, dict[str, Any]]:
    """The compiled task file with a rotate goal's turn set to the family's half turn."""
    if task != "object_rotate":
        return graph, {}
    seg_id = graph.learn[0].segments[0]
    segments = []
    override: dict[str, Any] = {}
    for seg in graph.segments:
        if seg.id == seg_id and seg.goal.rotation_rad != HALF_TURN_RAD:
            override = {"segment": seg_id, "compiled_rotation_rad": seg.goal.rotation_rad}
            seg = seg.model_copy(
                update={"goal": seg.goal.model_copy(update={"rotation_rad": HALF_TURN_RAD})}
            )
        segments.append(seg)
    return graph.model_copy(update={"segments": segments}), override


def run_task(task: str, k: int, args: argparse.Namespace) -> dict[str, Any]:
    from lfdc.compiler.compile import compile_video
    from lfdc.skills_lib.learned.goal_training import (
        TrainSettings,
        load_goal_demos,
        train_from_demos,
    )

    work = args.work / task
    train_seed = TRAIN_SEED + k * TASK_SEED_STEP
    held_seed = HELDOUT_SEED + k * TASK_SEED_STEP
    t0 = time.perf_counter()
    train_videos = record(task, train_seed, args.train_demos, work / "train")
    held_videos = record(task, held_seed, args.heldout_demos, work / "heldout")
    t_record = time.perf_counter() - t0
    # the task file a user would have: `lfdc compile` of the first training demo, its goal
    # set to the family's (a demo compiled alone may snap its half turn to 165 degrees)
    task_graph, override = task_file(compile_video(train_videos[0]).task, task)
    t1 = time.perf_counter()
    demos, skipped = load_goal_demos(train_videos, task_graph, None)
    held, held_skipped = load_goal_demos(held_videos, task_graph, None)
    t_compile = time.perf_counter() - t1
    settings = TrainSettings(steps=args.steps)
    clf = train_from_demos(
        demos,
        task_name=task_graph.task,
        segment_id=task_graph.learn[0].segments[0],
        seed=args.seed,
        settings=settings,
        progress=print,
    )
    clf.metrics["demos_skipped"] = skipped
    hashes = clf.save(work / "classifier")
    t2 = time.perf_counter()
    held_metrics = heldout_scores(clf, held, args.seed + 1)
    t_eval = time.perf_counter() - t2
    real = held_metrics["real"]
    return {
        "segment": clf.segment_id,
        "task_file_goal_override": override,
        "view": {
            "half_extent_m": clf.half_extent_m,
            "size_px": clf.size_px,
            "reference": clf.reference,
        },
        "threshold": clf.threshold,
        "train_seeds": [train_seed, train_seed + args.train_demos - 1],
        "heldout_seeds": [held_seed, held_seed + args.heldout_demos - 1],
        "train_demos_used": len(demos),
        "train_demos_skipped": skipped,
        "heldout_demos_used": len(held),
        "heldout_demos_skipped": held_skipped,
        "validation": clf.metrics["validation"],
        "heldout": held_metrics,
        "targets_met_on_heldout_real_frames": bool(
            real["accuracy"] >= TARGET_ACCURACY and real["false_positive_rate"] <= TARGET_FP
        ),
        "reward_call": reward_call_ms(clf, task),
        "timings_s": {
            "record": round(t_record, 1),
            "compile": round(t_compile, 1),
            "dataset": clf.metrics["dataset_s"],
            "fit": clf.metrics["fit_s"],
            "heldout_eval": round(t_eval, 1),
        },
        "files_sha256": hashes,
        "loss_per_100_steps": clf.metrics["loss_per_100_steps"],
    }


def git(*cmd: str) -> str:
    """Output of a git command in this checkout ('' when git is unavailable)."""
    out = subprocess.run(["git", *cmd], capture_output=True, text=True, check=False)
    return out.stdout.strip()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tasks", nargs="+", default=list(TASKS), choices=TASKS)
    ap.add_argument("--train-demos", type=int, default=50)
    ap.add_argument("--heldout-demos", type=int, default=10)
    ap.add_argument("--steps", type=int, default=800)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--work", type=Path, default=Path("/tmp/lfdc_bench_goal_classifier"))
    ap.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "goal_classifier.json"
    )
    args = ap.parse_args()
    import torch

    t0 = time.perf_counter()
    commit = git("rev-parse", "HEAD")  # the code measured: read before it runs
    dirty = bool(git("status", "--porcelain", "--untracked-files=no"))
    from lfdc.errors import LfdcError

    results: dict[str, Any] = {}
    for task in args.tasks:
        try:
            results[task] = run_task(task, TASKS.index(task), args)
        except LfdcError as exc:  # recorded, and the other task still runs
            results[task] = {"error": str(exc)}
    out = {
        "benchmark": "goal_classifier",
        "commit": commit,  # the header's, as read before the run
        "uncommitted_changes": dirty,
        "args": {k: str(v) if isinstance(v, Path) else v for k, v in vars(args).items()},
        "targets": {"accuracy": TARGET_ACCURACY, "false_positive_rate": TARGET_FP},
        "tasks": results,
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    write_results(
        args.out, out, torch=torch.__version__, load_avg=list(__import__("os").getloadavg())
    )
    for task, r in results.items():
        if "error" in r:
            print(f"{task}: {r['error']}")
            continue
        real = r["heldout"]["real"]
        print(
            f"{task}: held-out real frames accuracy {real['accuracy']:.3f}, "
            f"FP {real['false_positive_rate']:.3f} ({real['examples']} frames); "
            f"reward call {r['reward_call']['goal_probability_ms_median']} ms"
        )
    print(f"wrote {args.out} in {out['wall_s']} s")


if __name__ == "__main__":
    main()
