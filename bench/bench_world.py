"""Speed of the world and the camera (writes bench/results/world.json).

Physics steps per second with 2, 5 and 10 robots plus boxes: raw ``space.step``, ``World.step``
with the drive model working (robots moving), and the full control loop (read poses, a
vectorised go-to-point controller, ``set_wheel_speeds``, ``step``) every physics step.
Camera: 640x480 frames per second clean and with every effect on. Targets (issue 3, 2-core
machine, control loop included): 20,000 steps/s (2 robots), 5,000 (10 robots), 300 fps.

Run: ``python bench/bench_world.py``
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import write_results

from lfdc.sim.camera import OverheadCamera
from lfdc.sim.scene import EffectsSpec, ObjectSpec, RobotSpec, Scene
from lfdc.sim.world import World

OUT = Path(__file__).parent / "results" / "world.json"


def make_scene(robots: int, boxes: int) -> Scene:
    rs = [
        RobotSpec(id=i, x=0.08 + 0.07 * (i % 10), y=0.08 + 0.1 * (i // 10), theta=1.57)
        for i in range(robots)
    ]
    os_ = [
        ObjectSpec(id=f"box{k}", colour="red", size_m=0.06, x=0.15 + 0.2 * k, y=0.35)
        for k in range(boxes)
    ]
    return Scene(robots=rs, objects=os_)


def best_rate(fn, n: int, repeats: int = 3) -> float:
    """Best of ``repeats`` (the machine is shared and noisy): calls of ``fn`` per second."""
    rates = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn(n)
        rates.append(n / (time.perf_counter() - t))
    return max(rates)


def bench_physics(robots: int, boxes: int, steps: int) -> dict[str, float]:
    scene = make_scene(robots, boxes)

    w = World(scene)
    raw = best_rate(lambda k: [w.space.step(w.dt) for _ in range(k)], steps)

    w = World(scene)
    w.set_wheel_speeds(np.tile([0.05, 0.06], (robots, 1)))
    drive = best_rate(w.step, steps)

    w = World(scene)
    goal = np.array([0.4, 0.3])

    def loop(k: int, every: int = 1) -> None:
        for i in range(k):
            if i % every:
                w.step()
                continue
            p = w.robot_poses()
            d = goal - p[:, :2]
            err = np.arctan2(d[:, 1], d[:, 0]) - p[:, 2]
            err = (err + np.pi) % (2 * np.pi) - np.pi
            v = 0.1 * np.maximum(np.cos(err), 0.0)
            om = np.clip(4 * err, -5, 5) * 0.015
            w.set_wheel_speeds(np.stack([v - om, v + om], axis=1))
            w.step()

    control = best_rate(loop, steps)
    control_20hz = best_rate(lambda k: loop(k, 3), steps)
    return {
        "robots": robots,
        "boxes": boxes,
        "raw_space_step_per_s": round(raw),
        "world_step_moving_per_s": round(drive),
        "control_loop_every_step_per_s": round(control),
        "control_loop_20hz_3_substeps_per_s": round(control_20hz),
    }


def bench_camera(frames: int) -> dict[str, float]:
    scene = make_scene(5, 3)
    scene.zones = []
    w = World(scene)
    state = w.state()
    fx = EffectsSpec(seed=1, noise_sigma=4.0, blur_sigma_px=0.8, lighting_gradient=0.2, tilt_px=3.0)
    cam = OverheadCamera(scene.camera.model_copy(update={"effects": fx}), scene.table)
    cam.render(state)
    return {
        "size": [640, 480],
        "robots": 5,
        "objects": 3,
        "render_clean_fps": round(
            best_rate(lambda k: [cam.render_clean(state) for _ in range(k)], frames)
        ),
        "render_effects_fps": round(
            best_rate(lambda k: [cam.render(state) for _ in range(k)], frames)
        ),
        "render_small_64_fps": round(
            best_rate(lambda k: [cam.render_small(state) for _ in range(k)], frames)
        ),
    }


def main() -> None:
    # The machine is shared: a 1-minute load above the core count slows every number.
    load = round(os.getloadavg()[0], 2)
    results = {
        "physics_dt_s": 1 / 60,
        "physics": [
            bench_physics(2, 1, 6000),
            bench_physics(5, 2, 4000),
            bench_physics(10, 3, 3000),
        ],
        "camera": bench_camera(300),
        "targets": {"steps_2_robots": 20000, "steps_10_robots": 5000, "fps_640x480_effects": 300},
    }
    write_results(OUT, results, load_avg_1min_at_start=load)
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
