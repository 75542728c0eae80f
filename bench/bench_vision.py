"""Vision tracking benchmark: speed and accuracy against exact ground truth.

Two sources of video, both real mp4v files filmed by the simulator's camera: demos
recorded by the simulator (``lfdc.sim.demonstrators.record_demo``, truth in
``<video>.truth.json``), and scripted scenes (``lfdc.sim.scripted``, the heaviest with a
scripted hand over the table; the camera's own sweeping hand is measured by
bench_compiler). Each is tracked with ``track_video`` end to end (decode + detect + track,
both passes) and compared with its truth. Also times the whole ``lfdc compile`` command (a
fresh process, start to task file written) beside one bare OpenCV pass over the same video
(decode every frame, ArUco detector on the whole frame), interleaved in the same run.
Writes ``bench/results/vision.json``.

    python bench/bench_vision.py [--frames 300] [--robots 4] [--repeats 5]

Targets (issue 4): robot position RMS <= 5 mm, heading <= 2 deg, object position <= 5 mm,
robots tracked in >= 99 % of frames (>= 95 % with heavy camera effects), >= 300 frames/s.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np
from machine import provenance, write_results

from lfdc.compiler.tracks import Tracks
from lfdc.compiler.vision import track_video
from lfdc.files import atomic_write_text
from lfdc.sim.scene import EffectsSpec
from lfdc.sim.scripted import HEAVY_EFFECTS, ScriptedScene, demo_scene

RESULTS = Path(__file__).resolve().parent / "results" / "vision.json"


def timed_tracking(video: Path, repeats: int) -> tuple[Tracks, list[float], list[float]]:
    """Track ``video`` ``repeats`` times: the tracks, wall-clock and CPU seconds per run."""
    times: list[float] = []
    cpu: list[float] = []
    tracks = None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), _cpu_seconds()
        tracks = track_video(video)
        times.append(time.perf_counter() - t0)
        cpu.append(_cpu_seconds() - c0)
    assert tracks is not None
    return tracks, times, cpu


def _cpu_seconds() -> float:
    """CPU time of this process and of its finished children (the object detector's)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def accuracy(tracks: Tracks, scene: ScriptedScene) -> dict[str, float]:
    """RMS errors and tracked fractions against the scene's truth."""
    pos, ang, valid = [], [], []
    for rid, truth in scene.robots.items():
        try:
            r = tracks.robot(rid)
        except KeyError:
            valid.append(np.zeros(scene.n_frames, bool))
            continue
        v = r.valid
        pos.append(np.hypot(r.x[v] - truth[v, 0], r.y[v] - truth[v, 1]))
        ang.append(np.angle(np.exp(1j * (r.theta[v] - truth[v, 2]))))
        valid.append(v)
    all_valid = np.stack(valid)
    obj_err = []
    obj_valid = []
    for o in scene.objects:
        kind = "zone" if o.zone else "object"
        cands = [t for t in tracks.objects if t.colour == o.colour and t.kind == kind]
        if not cands:
            obj_valid.append(0.0)
            continue
        t = max(cands, key=lambda c: c.valid.sum())
        v = t.valid
        obj_err.append(np.hypot(t.x[v] - o.x[v], t.y[v] - o.y[v]))
        obj_valid.append(float(v.mean()))
    p = np.concatenate(pos) if pos else np.array([np.nan])
    a = np.concatenate(ang) if ang else np.array([np.nan])
    oe = np.concatenate(obj_err) if obj_err else np.array([np.nan])
    return {
        "robot_pos_rms_mm": 1000 * float(np.sqrt(np.mean(p**2))),
        "robot_heading_rms_deg": math.degrees(float(np.sqrt(np.mean(a**2)))),
        "robot_frames_tracked": float(all_valid.mean()),
        "frames_all_robots_tracked": float(all_valid.all(axis=0).mean()),
        "robot_frames_observed": float(np.mean([r.observed.mean() for r in tracks.robots]))
        if tracks.robots
        else 0.0,
        "object_pos_rms_mm": 1000 * float(np.sqrt(np.mean(oe**2))),
        "object_frames_tracked_min": float(min(obj_valid)) if obj_valid else 0.0,
        "object_tracks": len([t for t in tracks.objects if t.kind != "zone"]),
        "zone_tracks": len(tracks.zones),
    }


def run_case(
    name: str, effects: EffectsSpec, hand: bool, frames: int, robots: int, repeats: int, tmp: Path
) -> dict:
    """Render, write, then time ``repeats`` end-to-end runs (best and median)."""
    scene = demo_scene(n_frames=frames, n_robots=robots, effects=effects, hand=hand)
    path = scene.write(tmp / f"{name}.mp4")
    tracks, times, cpu = timed_tracking(path, repeats)
    cap = cv2.VideoCapture(str(path))
    t0 = time.perf_counter()
    n = 0
    while cap.read()[0]:
        n += 1
    decode_s = time.perf_counter() - t0
    out = {
        "frames": frames,
        "robots": robots,
        "effects": effects.model_dump(),
        "hand": hand,
        "fps_best": frames / min(times),
        "fps_median": frames / float(np.median(times)),
        "cpu_fps_best": frames / min(cpu),
        "decode_only_fps": n / decode_s,
        "realtime_factor_best": frames / min(times) / scene.fps,
    }
    out.update(accuracy(tracks, scene))
    return out


def sim_truth_accuracy(tracks: Tracks, truth) -> dict[str, float]:
    """The same metrics against a simulator truth file."""
    frames = truth.frame_count
    robots = {r.id: np.column_stack([r.x, r.y, r.theta]).astype(float) for r in truth.robots}
    objects = []
    for o in truth.objects:
        objects.append((o.colour, False, np.asarray(o.x), np.asarray(o.y), np.asarray(o.visible)))
    scene = ScriptedScene(n_frames=frames, robots=robots)
    out = accuracy(tracks, scene)
    errs, tracked = [], []
    for colour, _, x, y, vis in objects:
        cands = [t for t in tracks.objects if t.colour == colour and t.kind != "zone"]
        if not cands:
            tracked.append(0.0)
            continue
        t = max(cands, key=lambda c: (c.valid & vis).sum())
        v = t.valid & vis
        errs.append(np.hypot(t.x[v] - x[v], t.y[v] - y[v]))
        tracked.append(float(v.sum() / max(vis.sum(), 1)))
    e = np.concatenate(errs) if errs else np.array([np.nan])
    out["object_pos_rms_mm"] = 1000 * float(np.sqrt(np.mean(e**2)))
    out["object_frames_tracked_min"] = float(min(tracked)) if tracked else 0.0
    zerr = []
    for z in truth.zones:
        found = [t for t in tracks.zones if t.colour == z.colour]
        zerr.append(min((math.hypot(t.x[0] - z.x, t.y[0] - z.y) for t in found), default=math.inf))
    out["zone_pos_max_mm"] = 1000 * max(zerr) if zerr else 0.0
    out["zones_expected"] = len(truth.zones)
    return out


def run_sim_case(task: str, effects: dict | None, repeats: int, tmp: Path) -> dict:
    """Record one simulator demo, then time ``repeats`` end-to-end runs."""
    from lfdc.sim.demonstrators.record import record_demo
    from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for
    from lfdc.sim.scene import EffectsSpec

    fx = EffectsSpec(**effects) if effects else None
    video = record_demo(task, 1, None, tmp / f"{task}.mp4", effects=fx)
    truth = DemoGroundTruth.load(truth_path_for(video))
    tracks, times, cpu = timed_tracking(video, repeats)
    n = truth.frame_count
    out = {
        "source": "simulator",
        "task": task,
        "frames": n,
        "robots": len(truth.robots),
        "effects": effects or {},
        "fps_best": n / min(times),
        "fps_median": n / float(np.median(times)),
        "cpu_fps_best": n / min(cpu),
        "realtime_factor_best": n / min(times) / truth.fps,
    }
    out.update(sim_truth_accuracy(tracks, truth))
    return out


# The bare pass ``lfdc compile`` is held to: decode every frame, ArUco on the whole frame.
BARE_PASS = """
import sys, time
import cv2
cap = cv2.VideoCapture(sys.argv[1])
aruco = cv2.aruco
detector = aruco.ArucoDetector(
    aruco.getPredefinedDictionary(aruco.DICT_4X4_50), aruco.DetectorParameters()
)
frames, t0 = 0, time.perf_counter()
while True:
    ok, frame = cap.read()
    if not ok:
        break
    detector.detectMarkers(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY))
    frames += 1
print(frames, time.perf_counter() - t0)
"""


def compile_vs_bare_pass(task: str, seed: int, robots: int, repeats: int, tmp: Path) -> dict:
    """``lfdc compile`` in a fresh process (start to task file written) against the bare
    pass over the same demo, alternating, ``repeats`` times each."""
    from lfdc.sim.demonstrators.record import record_demo

    video = record_demo(task, seed, robots, tmp / f"compile_{task}_{seed}.mp4")
    out = tmp / "compiled.yaml"
    command = [sys.executable, "-m", "lfdc", "compile", str(video), "-o", str(out)]
    compile_s, bare_s, bare_loop_s, compile_cpu, bare_cpu = [], [], [], [], []
    frames = 0
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), _children_cpu_s()
        done = subprocess.run([sys.executable, "-c", BARE_PASS, str(video)], check=True,
                              capture_output=True, text=True)  # fmt: skip
        bare_s.append(time.perf_counter() - t0)
        bare_cpu.append(_children_cpu_s() - c0)
        frames, loop = done.stdout.split()
        bare_loop_s.append(float(loop))
        out.unlink(missing_ok=True)
        t0, c0 = time.perf_counter(), _children_cpu_s()
        subprocess.run(command, check=True, capture_output=True)
        compile_s.append(time.perf_counter() - t0)
        compile_cpu.append(_children_cpu_s() - c0)
        assert out.exists()
    return {
        "task": task,
        "seed": seed,
        "robots": robots,
        "frames": int(frames),
        "command": " ".join(["python", "-m", "lfdc", "compile", video.name, "-o", out.name]),
        "compile_end_to_end_s": compile_s,
        "bare_pass_process_s": bare_s,
        "bare_pass_loop_s": bare_loop_s,
        "compile_over_bare_loop_median": float(np.median(compile_s) / np.median(bare_loop_s)),
        "compile_over_bare_process_median": float(np.median(compile_s) / np.median(bare_s)),
        # CPU seconds (user + system) of each process and its children: on a machine shared
        # with other jobs, wall-clock seconds say more about the others than about lfdc.
        "compile_cpu_s": compile_cpu,
        "bare_pass_cpu_s": bare_cpu,
        "compile_over_bare_cpu_median": float(np.median(compile_cpu) / np.median(bare_cpu)),
    }


def _children_cpu_s() -> float:
    """CPU seconds of this process's finished children (and theirs, once waited for)."""
    t = os.times()
    return t.children_user + t.children_system


SIM_HEAVY = {
    "seed": 3,
    "noise_sigma": 8.0,
    "blur_sigma_px": 1.0,
    "lighting_gradient": 0.4,
    "tilt_px": 8.0,
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--robots", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--compile-demo", default="object_transport:3:2", help="task:seed:robots")
    ap.add_argument(
        "--compile-only",
        action="store_true",
        help="time only lfdc compile against the bare pass, updating that entry of --out",
    )
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        results = {} if args.compile_only else tracking_cases(args, Path(d))
        task, seed, robots = args.compile_demo.split(":")
        versus = compile_vs_bare_pass(task, int(seed), int(robots), args.repeats, Path(d))
        versus["load_average_1m"] = os.getloadavg()[0]
        print(
            f"lfdc compile, {versus['frames']} frames: median "
            f"{np.median(versus['compile_end_to_end_s']):.2f} s end to end; bare pass "
            f"{np.median(versus['bare_pass_loop_s']):.2f} s "
            f"({np.median(versus['bare_pass_process_s']):.2f} s as a process)",
            flush=True,
        )
    if args.compile_only:  # the entry says where it was made: the file's header does not
        report = json.loads(args.out.read_text())
        report["compile_vs_bare_pass"] = {**provenance(), **versus}
        atomic_write_text(args.out, json.dumps(report, indent=2) + "\n")
    else:
        report = {
            "note": "fps: wall-clock, end to end (decode + both passes + tracking), best of "
            "repeats; cpu_fps: frames per CPU-second of this process (all its threads) and "
            "of the object detection process, less sensitive to other jobs on the 2 shared "
            "cores; compile_vs_bare_pass: seconds, alternating runs of each",
            "resolution": [640, 480],
            "video_fps": 30,
            "cases": results,
            "compile_vs_bare_pass": versus,
        }
        write_results(
            args.out, report, load_average_1m_at_end=os.getloadavg()[0], opencv=cv2.__version__
        )
    print(f"wrote {args.out}")


def tracking_cases(args: argparse.Namespace, tmp: Path) -> dict[str, dict]:
    """The tracking cases: simulator demos, then scripted scenes."""
    results = {}
    for task in ("object_transport", "intruder_attack", "colour_sorting"):
        for fx_name, fx in (("clean", None), ("heavy", SIM_HEAVY)):
            name = f"sim_{task}_{fx_name}"
            results[name] = run_sim_case(task, fx, args.repeats, tmp)
            _print(name, results[name])
    cases = {
        "clean": (EffectsSpec(), False),
        "tilted_noisy": (
            EffectsSpec(noise_sigma=4.0, blur_sigma_px=0.8, lighting_gradient=0.15, tilt_px=6.0),
            False,
        ),
        "heavy": (HEAVY_EFFECTS, True),
    }
    for name, (fx, hand) in cases.items():
        key = f"scripted_{name}"
        results[key] = run_case(name, fx, hand, args.frames, args.robots, args.repeats, tmp)
        _print(key, results[key])
    return results


def _print(name: str, r: dict) -> None:
    print(
        f"{name:>30}: {r['fps_best']:.0f} fps (median {r['fps_median']:.0f}, "
        f"per CPU-second {r['cpu_fps_best']:.0f}), "
        f"robot {r['robot_pos_rms_mm']:.2f} mm / {r['robot_heading_rms_deg']:.2f} deg, "
        f"tracked {100 * r['robot_frames_tracked']:.1f} %, object {r['object_pos_rms_mm']:.2f} mm",
        flush=True,
    )


if __name__ == "__main__":
    main()
