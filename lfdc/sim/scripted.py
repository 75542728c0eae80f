"""Scripted footage: poses given per frame, filmed through the simulator's overhead camera.

The tracker is checked on pixels whose truth is known exactly; a scripted scene says where
every robot, object and zone is in each frame (no physics), and
:class:`~lfdc.sim.camera.OverheadCamera` draws it, so tests and benchmarks see the very
pixels a recorded demonstration has. A robot may be left out of chosen frames (a marker
dropout) and a hand may follow a scripted path over everything.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from lfdc.robot import DEFAULT_ROBOT, RobotModel
from lfdc.sim.camera import OverheadCamera, hand_polygon
from lfdc.sim.scene import CameraSpec, EffectsSpec, ObjectSpec, TableSpec, ZoneSpec
from lfdc.sim.world import WorldState

# The hand's long axis turned this far from the table's y axis (a hand reaching in aslant).
SCRIPTED_HAND_TURN_RAD = math.radians(30.0)
# A poor camera for scripted footage: noise, a 3-pixel blur, uneven light and a slight tilt.
HEAVY_EFFECTS = EffectsSpec(
    seed=3, noise_sigma=6.0, blur_sigma_px=0.8, lighting_gradient=0.25, tilt_px=6.0
)


@dataclass
class ScriptedObject:
    """An object and its pose per frame (arrays of length n); a zone stands still at its
    first pose and is drawn as the simulator paints zones (axis-aligned)."""

    colour: str
    shape: str  # box | cylinder | triangle
    size_m: float
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    zone: bool = False
    marked: bool = False


@dataclass
class ScriptedScene:
    """What the camera films in each frame, in table metres."""

    n_frames: int
    fps: float = 30.0
    robots: dict[int, np.ndarray] = field(default_factory=dict)  # id -> (n, 3) x, y, theta
    objects: list[ScriptedObject] = field(default_factory=list)
    effects: EffectsSpec = field(default_factory=EffectsSpec)
    hidden: dict[int, list[int]] = field(default_factory=dict)  # robot id -> frames not drawn
    hand_path: list[tuple[float, float] | None] = field(default_factory=list)  # per frame
    table: TableSpec = field(default_factory=TableSpec)
    robot: RobotModel = field(default_factory=lambda: DEFAULT_ROBOT)  # every robot's body

    def camera(self) -> OverheadCamera:
        """The simulator's camera with this scene's effects (the hand is scripted, not its own)."""
        fx = self.effects.model_copy(update={"hand_occluder": False})
        return OverheadCamera(CameraSpec(fps=self.fps, effects=fx), self.table)

    def states(self) -> Iterator[WorldState]:
        """The world as the camera sees it, frame by frame."""
        things = [o for o in self.objects if not o.zone]
        specs = tuple(
            ObjectSpec(
                id=f"o{k}",
                shape=o.shape,
                colour=o.colour,
                size_m=o.size_m,
                x=0,
                y=0,
                marked=o.marked,
            )
            for k, o in enumerate(things)
        )
        zones = tuple(
            ZoneSpec(
                id=f"z{k}", colour=o.colour, x=float(o.x[0]), y=float(o.y[0]),
                width_m=o.size_m, height_m=o.size_m,
            )
            for k, o in enumerate(o for o in self.objects if o.zone)
        )  # fmt: skip
        robot = self.robot
        for i in range(self.n_frames):
            ids = [rid for rid in self.robots if i not in self.hidden.get(rid, ())]
            poses = np.array([self.robots[rid][i] for rid in ids], float).reshape(-1, 3)
            yield WorldState(
                time_s=i / self.fps,
                robot_ids=tuple(ids),
                robot_poses=poses,
                robot_sizes_m=(robot.size_m,) * len(ids),
                marker_sides_m=(robot.marker_side_m,) * len(ids),
                objects=specs,
                object_poses=np.array([(o.x[i], o.y[i], o.theta[i]) for o in things]).reshape(
                    -1, 3
                ),
                object_visible=(True,) * len(specs),
                zones=zones,
            )

    def hand_at(self, frame: int) -> np.ndarray | None:
        """The hand's outline (table metres) in ``frame``, or None when there is none."""
        if not self.hand_path:
            return None
        centre = self.hand_path[frame % len(self.hand_path)]
        if centre is None:
            return None
        return hand_polygon(np.array(centre, float), SCRIPTED_HAND_TURN_RAD)

    def frames(self, camera: OverheadCamera | None = None) -> Iterator[np.ndarray]:
        """Every frame, rendered with the camera's effects."""
        cam = camera or self.camera()
        for i, state in enumerate(self.states()):
            yield cam.render(state, self.hand_at(i))

    def write(self, path: str | Path, fourcc: str = "mp4v") -> Path:
        """Film the scene into a video file."""
        return write_video(path, self.frames(), self.fps, fourcc)


def write_video(
    path: str | Path, frames: Iterator[np.ndarray], fps: float, fourcc: str = "mp4v"
) -> Path:
    """Write frames with cv2.VideoWriter (``mp4v`` by default); returns the path."""
    writer = None
    try:
        for f in frames:
            if writer is None:
                h, w = f.shape[:2]
                writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*fourcc), fps, (w, h))
                if not writer.isOpened():
                    raise OSError(f"cannot open a {fourcc} writer for {path}")
            writer.write(f)
    finally:
        if writer is not None:
            writer.release()
    return Path(path)


def demo_scene(
    n_frames: int = 90,
    n_robots: int = 3,
    effects: EffectsSpec | None = None,
    seed: int = 0,
    hand: bool = False,
) -> ScriptedScene:
    """Robots on circles, a pushed box, a cylinder, a triangle and a zone; with ``hand``, a
    hand sweeping across the table over them."""
    rng = np.random.default_rng(seed)
    t = np.arange(n_frames) / 30.0
    robots = {}
    for k in range(n_robots):
        cx, cy = 0.2 + 0.18 * k, 0.22 + 0.1 * (k % 2)
        r, w = 0.06, 0.6 + 0.15 * k
        ph = rng.uniform(0, 2 * math.pi)
        x = cx + r * np.cos(w * t + ph)
        y = cy + r * np.sin(w * t + ph)
        theta = np.mod(w * t + ph + math.pi / 2 + math.pi, 2 * math.pi) - math.pi
        robots[k] = np.column_stack([x, y, theta])
    push = np.clip((t - 0.5) / 2.0, 0, 1)
    still = np.full(n_frames, 1.0)
    objects = [
        ScriptedObject("yellow", "box", 0.05, 0.25 + 0.10 * push, 0.45 * still, 0.1 + 0.2 * push),
        ScriptedObject("blue", "cylinder", 0.045, 0.55 * still, 0.47 * still, 0 * still),
        ScriptedObject("red", "triangle", 0.05, 0.68 * still, 0.2 * still, 0.3 * still),
        ScriptedObject("green", "box", 0.12, 0.62 * still, 0.45 * still, 0 * still, zone=True),
    ]
    path: list[tuple[float, float] | None] = []
    if hand:
        path = [
            (0.1 + 0.6 * (i / max(n_frames - 1, 1)), 0.3 + 0.1 * math.sin(i / 10))
            for i in range(n_frames)
        ]
    fx = effects or EffectsSpec()
    return ScriptedScene(
        n_frames=n_frames, robots=robots, objects=objects, effects=fx, hand_path=path
    )
