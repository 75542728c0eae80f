"""Run a demonstrator and record it: an mp4 from the overhead camera plus its ground truth.

Physics runs at 60 Hz, the teleoperator at 20 Hz, the camera at the scene's frame rate
(30 fps by default: one frame every second physics step). The video and the truth file are
written to temporary names in the target folder and renamed at the end, so an interrupted
recording leaves nothing behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lfdc.errors import LfdcError, VideoError
from lfdc.series import true_runs
from lfdc.sim.demonstrators.base import CONTROL_EVERY, Demonstrator
from lfdc.sim.generate import generate_scene
from lfdc.sim.groundtruth import (
    ContactEvent,
    DemoGroundTruth,
    ObjectTrack,
    RobotTrack,
    SkillInterval,
    ZoneTruth,
    contact_kind,
    truth_path_for,
)
from lfdc.sim.scene import EffectsSpec, Scene
from lfdc.sim.world import World, WorldState


class TruthRecorder:
    """Accumulates per-frame poses, contact events and skill intervals."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.frames = 0
        self.robot_rows: list[np.ndarray] = []
        self.object_rows: list[np.ndarray] = []
        self.visible_rows: list[tuple[bool, ...]] = []
        self.contacts: list[ContactEvent] = []
        self.skills: list[SkillInterval] = []
        self.touch_rows: list[set[frozenset[str]]] = []
        self._touch: set[frozenset[str]] = set()
        self._open: dict[int, tuple[str, str | None, int]] = {}

    def frame(
        self,
        state: WorldState,
        touching: set[frozenset[str]],
        skills: list[tuple[str | None, str | None]],
    ) -> None:
        k = self.frames
        self.robot_rows.append(state.robot_poses.copy())
        self.object_rows.append(state.object_poses.copy())
        self.visible_rows.append(state.object_visible)
        for event, pairs in (("end", self._touch - touching), ("begin", touching - self._touch)):
            for pair in sorted(pairs, key=sorted):
                a, b = sorted(pair)
                kind = contact_kind(a, b)
                if kind is not None:
                    self.contacts.append(ContactEvent(frame=k, kind=kind, a=a, b=b, event=event))  # type: ignore[arg-type]
        self._touch = set(touching)
        self.touch_rows.append(self._touch)
        for rid, (skill, target) in zip(state.robot_ids, skills, strict=True):
            current = self._open.get(rid)
            if current is not None and (current[0], current[1]) != (skill, target):
                self._close(rid, k - 1)
                current = None
            if current is None and skill is not None:
                self._open[rid] = (skill, target, k)
        self.frames += 1

    def _close(self, rid: int, end: int) -> None:
        skill, target, start = self._open.pop(rid)
        self.skills.append(
            SkillInterval(
                robot=rid,
                skill=skill,  # type: ignore[arg-type]
                start_frame=start,
                end_frame=max(start, end),
                target=target,
            )
        )

    def finish(
        self, task: str, seed: int, fps: float, homography: np.ndarray, success: bool
    ) -> DemoGroundTruth:
        for rid in list(self._open):
            self._close(rid, self.frames - 1)
        rp = np.array(self.robot_rows).reshape(self.frames, -1, 3)
        op = np.array(self.object_rows).reshape(self.frames, -1, 3)
        ids = [r.id for r in self.scene.robots]
        # Who pushes what: a leader or an intruder drives itself, whoever touches it.
        pushing = {
            (rid, o.id): np.array([frozenset((f"robot:{rid}", o.id)) in t for t in self.touch_rows])
            for rid in ids
            for o in self.scene.objects
            if o.kind == "object"
        }
        self.skills = idle_when_still(
            self.skills,
            {rid: rp[:, i] for i, rid in enumerate(ids)},
            fps,
            {o.id: op[:, j] for j, o in enumerate(self.scene.objects)},
            pushing,
        )
        robots = [
            RobotTrack(
                id=r.id, x=_col(rp[:, i, 0]), y=_col(rp[:, i, 1]), theta=_col(rp[:, i, 2], 5)
            )
            for i, r in enumerate(self.scene.robots)
        ]
        objects = [
            ObjectTrack(
                id=o.id,
                kind=o.kind,
                shape=o.shape,
                colour=o.colour,
                size_m=o.size_m,
                x=_col(op[:, j, 0]),
                y=_col(op[:, j, 1]),
                theta=_col(op[:, j, 2], 5),
                visible=[bool(v[j]) for v in self.visible_rows],
            )
            for j, o in enumerate(self.scene.objects)
        ]
        cam = self.scene.camera
        return DemoGroundTruth(
            task=task,
            seed=seed,
            fps=fps,
            frame_count=self.frames,
            width_px=cam.width_px,
            height_px=cam.height_px,
            table_width_m=self.scene.table.width_m,
            table_height_m=self.scene.table.height_m,
            homography_table_to_pixel=[[float(v) for v in row] for row in homography],
            robots=robots,
            objects=objects,
            zones=[ZoneTruth(**z.model_dump()) for z in self.scene.zones],
            contacts=self.contacts,
            skills=self.skills,
            success=success,
        )


# A robot slower than this (the compiler's default motion threshold), turning slower than
# this, for this long, is standing still ...
STILL_MPS = 0.01
STILL_RAD_S = 0.3
STILL_MIN_S = 0.3
# ... unless it pushes an object that gives: one drifting faster than this, or turning
# faster than this, over two seconds (the compiler's thresholds for a pushed object).
GIVING_MPS = STILL_MPS / 2
GIVING_RAD_S = 0.025


def _rates(p: np.ndarray, fps: float, half: int) -> tuple[np.ndarray, np.ndarray]:
    """Speed (m/s) and turn rate (rad/s) of (T, 3) poses over ``2 * half`` frames."""
    n = len(p)
    idx = np.arange(n)
    lo, hi = np.maximum(idx - half, 0), np.minimum(idx + half, n - 1)
    span = np.maximum(hi - lo, 1) / fps
    heading = np.unwrap(p[:, 2])
    return (
        np.hypot(p[hi, 0] - p[lo, 0], p[hi, 1] - p[lo, 1]) / span,
        np.abs(heading[hi] - heading[lo]) / span,
    )


def idle_when_still(
    skills: list[SkillInterval],
    poses: dict[int, np.ndarray],
    fps: float,
    objects: dict[str, np.ndarray] | None = None,
    pushing: dict[tuple[int, str], np.ndarray] | None = None,
) -> list[SkillInterval]:
    """Skill intervals with the stretches where their robot stands still cut out.

    Labels say what a viewer sees: a robot waiting at its slot for the leader to move, or
    pressing against something that does not give, is idle whatever the operator meant.
    But a robot creeping against its target while the target turns or slides (two robots
    turning a heavy box at 3 degrees a second) is pushing it, however slowly it goes.
    ``poses`` holds each robot's (T, 3) true poses, ``objects`` each object's, and
    ``pushing[(robot, object)]`` the frames the two touch.
    """
    still: dict[int, np.ndarray] = {}
    for rid, p in poses.items():
        # Speeds over 5 frames: the physics' sub-millimetre settling is no motion.
        v, w = _rates(p, fps, 2)
        # Only runs of at least STILL_MIN_S count: a robot reversing passes through zero.
        keep = np.zeros(len(p), dtype=bool)
        for a, b in true_runs((v < STILL_MPS) & (w < STILL_RAD_S)):
            if b - a >= round(STILL_MIN_S * fps):
                keep[a:b] = True
        still[rid] = keep
    giving: dict[str, np.ndarray] = {}
    for oid, p in (objects or {}).items():
        v, w = _rates(p, fps, round(fps))
        giving[oid] = (v > GIVING_MPS) | (w > GIVING_RAD_S)
    out: list[SkillInterval] = []
    for s in skills:
        idle = still[s.robot]
        touch = (pushing or {}).get((s.robot, s.target or ""))
        if touch is not None and s.target in giving:
            idle = idle & ~(touch & giving[s.target])
        for a, b in true_runs(~idle[s.start_frame : s.end_frame + 1]):
            out.append(
                s.model_copy(
                    update={
                        "start_frame": s.start_frame + a,
                        "end_frame": s.start_frame + b - 1,
                    }
                )
            )
    out.sort(key=lambda s: (s.robot, s.start_frame))
    return out


def _col(values: np.ndarray, digits: int = 5) -> list[float]:
    return [round(float(v), digits) for v in values]


@dataclass
class DemoRun:
    """The outcome of running a demonstrator without (or with) a camera."""

    scene: Scene
    world: World
    demonstrator: Demonstrator
    recorder: TruthRecorder
    success: bool


def run_demo(
    scene: Scene, seed: int, on_frame: Callable[[WorldState], None] | None = None
) -> DemoRun:
    """Drive the scene's task with its teleoperator until done; call ``on_frame`` per frame."""
    if scene.task is None:
        raise LfdcError("the scene has no 'task' to demonstrate")
    from lfdc.sim.families import FAMILIES

    family = FAMILIES.get(scene.task)
    world = World(scene)
    demo = family.demonstrator(scene, world, np.random.default_rng([seed, 101]))
    recorder = TruthRecorder(scene)
    frame_every = 60.0 / scene.camera.fps
    next_frame = 0.0
    step = 0
    while True:
        if step % CONTROL_EVERY == 0:
            world.set_wheel_speeds(demo.control())
            if demo.over():
                break
        if step >= next_frame - 1e-9:
            state = world.state()
            if on_frame is not None:
                on_frame(state)
            recorder.frame(state, world.contacts(), demo.skills)
            next_frame += frame_every
        world.step()
        step += 1
    return DemoRun(scene, world, demo, recorder, bool(demo.success()))


def record_demo(
    task: str,
    seed: int,
    robots: int | None,
    out_path: str | os.PathLike[str],
    effects: EffectsSpec | None = None,
    scene: Scene | None = None,
) -> Path:
    """Record ``task`` as an mp4 (fourcc mp4v) plus ``<video>.truth.json``; return the video path."""
    import cv2

    from lfdc.sim.camera import OverheadCamera

    if scene is None:
        scene = generate_scene(task, seed, robots)
    if effects is not None:
        scene = scene.model_copy(
            update={"camera": scene.camera.model_copy(update={"effects": effects})}
        )
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    cam = OverheadCamera(scene.camera, scene.table)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp.mp4", dir=out.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    size = (scene.camera.width_px, scene.camera.height_px)
    writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter.fourcc(*"mp4v"), scene.camera.fps, size)
    try:
        if not writer.isOpened():
            raise VideoError(f"{out}: cannot open an mp4v video writer")

        def write(state: WorldState) -> None:
            writer.write(cam.render(state))

        run = run_demo(scene, seed, write)
        writer.release()
        truth = run.recorder.finish(
            task, seed, scene.camera.fps, cam.homography_table_to_pixel, run.success
        )
        truth_tmp = tmp.with_name(tmp.name + ".truth.json")
        truth.save(truth_tmp)
        os.chmod(tmp, 0o644)
        os.chmod(truth_tmp, 0o644)
        os.replace(tmp, out)
        os.replace(truth_tmp, truth_path_for(out))
    except BaseException:
        writer.release()
        tmp.unlink(missing_ok=True)
        tmp.with_name(tmp.name + ".truth.json").unlink(missing_ok=True)
        raise
    return out


def record_successful_demos(
    task: str,
    count: int,
    seed: int,
    robots: int | None,
    folder: Path,
    *,
    clean: bool = False,
    reuse: bool = False,
    on_recorded: Callable[[Path], None] | None = None,
) -> list[Path]:
    """Record ``count`` demos of ``task`` into ``folder`` from seed ``seed`` on; a botched
    demonstration is redone with the next seed, as a person would redo it.

    ``reuse``: a video already in ``folder`` for a seed whose demonstration succeeds is
    kept, so a rerun records only what is missing. Too many failures is a user error.
    """
    paths: list[Path] = []
    candidate = seed
    while len(paths) < count:
        if candidate - seed > 4 * count + 20:
            raise LfdcError(
                f"{task}: too many failed demonstrations; recorded {len(paths)} of {count}"
            )
        scene = generate_scene(task, candidate, robots)
        if run_demo(scene, candidate).success:
            out = folder / f"{task}_{candidate:05d}.mp4"
            if not (reuse and out.exists()):
                fx = EffectsSpec(seed=candidate) if clean else None
                record_demo(task, candidate, robots, out, effects=fx, scene=scene)
            paths.append(out)
            if on_recorded is not None:
                on_recorded(out)
        candidate += 1
    return paths
