"""The scene file: one table top, its robots, objects, zones and camera.

The recorder, the simulator and the executor all read the same :class:`Scene`, so a
demonstration and its re-enactment start from the very same world. Units are SI; the table
frame has its origin at the table's lower-left corner as seen in the image, x to the right,
y up the image, headings in radians CCW from +x.
"""

from __future__ import annotations

import itertools
import math
import os
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from lfdc.dsl.vocab import PALETTE_BGR, ColourName, Shape, StrictModel
from lfdc.dsl.yamlio import (
    Diagnostic,
    did_you_mean,
    dump_yaml_text,
    format_loc,
    load_model,
    model_to_yaml_tree,
    node_position,
)
from lfdc.errors import SceneFileError
from lfdc.files import atomic_write_text
from lfdc.robot import MAX_ROBOTS, RobotModel
from lfdc.sim.table import TABLE_HEIGHT_M, TABLE_WIDTH_M

ArucoDictName = Literal[
    "DICT_4X4_50",
    "DICT_4X4_100",
    "DICT_5X5_50",
    "DICT_5X5_100",
    "DICT_6X6_50",
    "DICT_6X6_100",
    "DICT_ARUCO_ORIGINAL",
]
ObjectKind = Literal["object", "intruder", "leader"]
PosFloat = Annotated[float, Field(gt=0)]
Point = tuple[float, float]

# Largest robot id a marker may carry; 46..49 are the table corner markers.
MAX_ROBOT_ID = 39
# Most objects and zones: a table top crowded past this leaves no room to push.
MAX_OBJECTS = 40
MAX_ZONES = 20
# Largest table side: past it the camera's pixels per metre drop below a readable marker.
MAX_TABLE_SIDE_M = 5.0
# Camera frame rates a video file and the 60 Hz physics can carry (a frame every 1..60 steps).
MIN_CAMERA_FPS = 1.0
MAX_CAMERA_FPS = 240.0
# Heaviest object: a pushed box on a table top, 300x the default.
MAX_MASS_KG = 50.0
# Latest time (s) an intruder appears or a leader starts: an hour of simulated time.
MAX_START_S = 3600.0
# Fastest leader: 100x a robot's top speed would be no leader to follow.
MAX_LEADER_SPEED_MPS = 15.0
CORNER_MARKER_IDS: dict[str, int] = {
    "lower_left": 46,
    "lower_right": 47,
    "upper_right": 48,
    "upper_left": 49,
}
CORNER_MARKER_SIDE_M = 0.05
CORNER_MARKER_INSET_M = 0.035


def _check_colour(value: str) -> str:
    if value not in PALETTE_BGR:
        raise ValueError(f"unknown colour '{value}'{did_you_mean(value, PALETTE_BGR)}")
    return value


class TableSpec(StrictModel):
    """The table top: its size and the walls standing at its edge."""

    width_m: Annotated[float, Field(gt=0, le=MAX_TABLE_SIDE_M)] = TABLE_WIDTH_M
    height_m: Annotated[float, Field(gt=0, le=MAX_TABLE_SIDE_M)] = TABLE_HEIGHT_M
    wall_thickness_m: Annotated[float, Field(gt=0, le=MAX_TABLE_SIDE_M)] = 0.02


class EffectsSpec(StrictModel):
    """Camera imperfections, all drawn from ``seed`` so a video can be made again bit for bit."""

    seed: Annotated[int, Field(ge=0)] = 0
    noise_sigma: Annotated[float, Field(ge=0, le=50)] = 0.0
    blur_sigma_px: Annotated[float, Field(ge=0, le=5)] = 0.0
    # Fraction of brightness lost across the image by a linear light gradient.
    lighting_gradient: Annotated[float, Field(ge=0, le=0.8)] = 0.0
    # Largest displacement (px) of an image corner by the perspective warp of a slight tilt.
    tilt_px: Annotated[float, Field(ge=0, le=30)] = 0.0
    # A hand (a 9 x 14 cm skin-coloured ellipse) sweeping to and fro across the table above
    # everything, covering robots and objects as it passes.
    hand_occluder: bool = False

    @classmethod
    def strong(cls, seed: int, hand: bool = False) -> EffectsSpec:
        """A poor camera: the "heavy effects" of the compiler benchmark (with ``hand``) and
        of the classifier's training demos."""
        return cls(
            seed=seed,
            noise_sigma=8.0,
            blur_sigma_px=1.2,
            lighting_gradient=0.4,
            tilt_px=4.0,
            hand_occluder=hand,
        )


class CameraSpec(StrictModel):
    """The overhead camera: image size, frame rate, marker dictionary and effects."""

    width_px: Annotated[int, Field(ge=32, le=4096)] = 640
    height_px: Annotated[int, Field(ge=32, le=4096)] = 480
    fps: Annotated[float, Field(ge=MIN_CAMERA_FPS, le=MAX_CAMERA_FPS)] = 30.0
    margin_px: Annotated[int, Field(ge=0, le=400)] = 40
    dictionary: ArucoDictName = "DICT_4X4_50"
    effects: EffectsSpec = EffectsSpec()


class RobotSpec(StrictModel):
    """One robot's id (= its ArUco marker id) and start pose."""

    id: Annotated[int, Field(ge=0, le=MAX_ROBOT_ID)]
    x: float
    y: float
    theta: float = 0.0
    params: RobotModel | None = None


class CirclePath(StrictModel):
    """A parametric arc: centre, radius, start angle and signed sweep (+ is CCW)."""

    cx: float
    cy: float
    radius_m: PosFloat
    start_rad: float = 0.0
    sweep_rad: float = 2 * math.pi


class LeaderPath(StrictModel):
    """A leader's route at a constant speed: waypoints joined by straight segments, or an arc."""

    waypoints: Annotated[list[Point], Field(min_length=2)] | None = None
    circle: CirclePath | None = None
    speed_mps: Annotated[float, Field(gt=0, le=MAX_LEADER_SPEED_MPS)] = 0.04
    start_s: Annotated[float, Field(ge=0, le=MAX_START_S)] = 0.0
    loop: bool = False

    @model_validator(mode="after")
    def _one_shape(self) -> LeaderPath:
        if (self.waypoints is None) == (self.circle is None):
            raise ValueError("a path needs exactly one of 'waypoints' or 'circle'")
        return self

    def points(self) -> list[Point]:
        """The route as a polyline (an arc is sampled every ~3 degrees)."""
        if self.waypoints is not None:
            return list(self.waypoints)
        c = self.circle
        assert c is not None
        n = max(2, math.ceil(abs(c.sweep_rad) / math.radians(3)) + 1)
        angles = [c.start_rad + c.sweep_rad * k / (n - 1) for k in range(n)]
        return [(c.cx + c.radius_m * math.cos(a), c.cy + c.radius_m * math.sin(a)) for a in angles]

    def length_m(self) -> float:
        """Length of one pass along the route (the polyline of :meth:`points`)."""
        pts = self.points()
        return sum(math.dist(a, b) for a, b in itertools.pairwise(pts))


class ObjectSpec(StrictModel):
    """A pushable object, an intruder (appears at ``appear_s``; with a ``path`` it moves
    along it after appearing) or a leader (follows ``path``)."""

    id: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_\-]*$")]
    kind: ObjectKind = "object"
    shape: Shape = "box"
    colour: ColourName
    # Box side, cylinder diameter, or equilateral triangle side (m).
    size_m: PosFloat
    mass_kg: Annotated[float, Field(gt=0, le=MAX_MASS_KG)] = 0.15
    # Coulomb coefficient against the table (also used between bodies).
    friction: Annotated[float, Field(ge=0, le=2)] = 0.4
    x: float
    y: float
    theta: float = 0.0
    # A white dot towards the object's +theta side, so a camera can see its heading.
    marked: bool = False
    appear_s: Annotated[float, Field(ge=0, le=MAX_START_S)] = 0.0
    path: LeaderPath | None = None

    @field_validator("colour")
    @classmethod
    def _known_colour(cls, value: str) -> str:
        return _check_colour(value)

    @model_validator(mode="after")
    def _kind_fields(self) -> ObjectSpec:
        if self.kind == "leader" and self.path is None:
            raise ValueError("a leader needs a 'path'")
        if self.kind == "object" and self.path is not None:
            raise ValueError("only a leader or an intruder may have a 'path'")
        return self


FaultKind = Literal["hand", "marker", "stuck", "slip"]
FAULT_KINDS: tuple[FaultKind, ...] = ("hand", "marker", "stuck", "slip")


class RobotFault(StrictModel):
    """Something wrong with one robot from ``start_s`` for ``duration_s``."""

    robot: Annotated[int, Field(ge=0, le=MAX_ROBOT_ID)]
    start_s: Annotated[float, Field(ge=0, le=MAX_START_S)]
    duration_s: Annotated[float, Field(gt=0, le=MAX_START_S)]

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.start_s + self.duration_s


class SlipFault(RobotFault):
    """Wheel slip: the robot moves at ``traction`` times what its wheels turn."""

    traction: Annotated[float, Field(gt=0, lt=1)] = 0.5


class FaultsSpec(StrictModel):
    """Injected robot faults (``lfdc eval --faults``); the hand fault is the camera's
    ``effects.hand_occluder``."""

    marker: RobotFault | None = None  # the robot's marker hidden (taped over)
    stuck: RobotFault | None = None  # the robot's wheels stalled
    slip: SlipFault | None = None

    def traction(self, robot: int, t: float) -> float:
        """How much of its wheels' motion ``robot`` makes at time ``t`` (1: all)."""
        if self.stuck is not None and self.stuck.robot == robot and self.stuck.active(t):
            return 0.0
        if self.slip is not None and self.slip.robot == robot and self.slip.active(t):
            return self.slip.traction
        return 1.0

    def marker_hidden(self, robot: int, t: float) -> bool:
        return self.marker is not None and self.marker.robot == robot and self.marker.active(t)


class ZoneSpec(StrictModel):
    """A flat coloured goal rectangle painted on the table (no physics)."""

    id: Annotated[str, Field(pattern=r"^[A-Za-z][A-Za-z0-9_\-]*$")]
    colour: ColourName
    x: float
    y: float
    width_m: PosFloat
    height_m: PosFloat

    @field_validator("colour")
    @classmethod
    def _known_colour(cls, value: str) -> str:
        return _check_colour(value)


class Scene(StrictModel):
    """Everything the simulator and the camera need to build one table top."""

    version: Literal[1] = 1
    task: str | None = None  # a task family's name (lfdc.sim.families)
    seed: Annotated[int, Field(ge=0)] = 0
    table: TableSpec = TableSpec()
    camera: CameraSpec = CameraSpec()
    robot_defaults: RobotModel = RobotModel()
    robots: list[RobotSpec] = Field(default_factory=list, max_length=MAX_ROBOTS)
    objects: list[ObjectSpec] = Field(default_factory=list, max_length=MAX_OBJECTS)
    zones: list[ZoneSpec] = Field(default_factory=list, max_length=MAX_ZONES)
    faults: FaultsSpec = FaultsSpec()

    def robot_params(self, robot: RobotSpec) -> RobotModel:
        """The robot's own parameters, or the scene's defaults."""
        return robot.params or self.robot_defaults


# --- geometry shared with the world and the camera ----------------------------------------


def object_outline(shape: str, size_m: float, x: float, y: float, theta: float) -> list[Point]:
    """Footprint polygon (CCW, table metres); a cylinder is a 32-gon."""
    c, s = math.cos(theta), math.sin(theta)
    if shape == "box":
        h = size_m / 2
        local = [(h, h), (-h, h), (-h, -h), (h, -h)]
    elif shape == "triangle":
        r = size_m / math.sqrt(3)  # circumradius; one vertex points along +theta
        local = [
            (r * math.cos(a), r * math.sin(a)) for a in (0.0, 2 * math.pi / 3, 4 * math.pi / 3)
        ]
    else:
        r = size_m / 2
        local = [
            (r * math.cos(a), r * math.sin(a)) for a in (2 * math.pi * k / 32 for k in range(32))
        ]
    return [(x + c * px - s * py, y + s * px + c * py) for px, py in local]


def _overlap(a: list[Point], b: list[Point], tol: float = 1e-4) -> bool:
    """Separating-axis test for two convex polygons; touching within ``tol`` is not overlap."""
    for poly in (a, b):
        for i in range(len(poly)):
            x1, y1 = poly[i]
            x2, y2 = poly[(i + 1) % len(poly)]
            nx, ny = y2 - y1, x1 - x2
            norm = math.hypot(nx, ny) or 1.0
            nx, ny = nx / norm, ny / norm
            pa = [nx * px + ny * py for px, py in a]
            pb = [nx * px + ny * py for px, py in b]
            if max(pa) <= min(pb) + tol or max(pb) <= min(pa) + tol:
                return False
    return True


def semantic_problems(scene: Scene) -> list[tuple[tuple[int | str, ...], str]]:
    """What pydantic cannot see: duplicate ids, bodies off the table or inside each other."""
    problems: list[tuple[tuple[int | str, ...], str]] = []
    if scene.task is not None:
        from lfdc.sim.families import FAMILIES

        if scene.task not in FAMILIES:
            names = FAMILIES.names()
            problems.append(
                (
                    ("task",),
                    f"unknown task family '{scene.task}'{did_you_mean(scene.task, names)}; "
                    f"one of {', '.join(names)}",
                )
            )
    w, h = scene.table.width_m, scene.table.height_m
    bodies: list[tuple[tuple[int | str, ...], str, list[Point]]] = []
    seen_robot: set[int] = set()
    for i, robot in enumerate(scene.robots):
        if robot.id in seen_robot:
            problems.append((("robots", i, "id"), f"duplicate robot id {robot.id}"))
        seen_robot.add(robot.id)
        size = scene.robot_params(robot).size_m
        bodies.append(
            (
                ("robots", i),
                f"robot {robot.id}",
                object_outline("box", size, robot.x, robot.y, robot.theta),
            )
        )
    seen_obj: set[str] = set()
    for i, obj in enumerate(scene.objects):
        if obj.id in seen_obj:
            problems.append((("objects", i, "id"), f"duplicate object id '{obj.id}'"))
        seen_obj.add(obj.id)
        bodies.append(
            (
                ("objects", i),
                f"object '{obj.id}'",
                object_outline(obj.shape, obj.size_m, obj.x, obj.y, obj.theta),
            )
        )
        if obj.path is not None:
            kind = "waypoints" if obj.path.waypoints is not None else "circle"
            for k, (px, py) in enumerate(obj.path.points()):
                if not (0 <= px <= w and 0 <= py <= h):
                    problems.append(
                        (
                            ("objects", i, "path", kind, k)
                            if kind == "waypoints"
                            else ("objects", i, "path", kind),
                            f"waypoint ({px:g}, {py:g}) is outside the {w:g} x {h:g} m table",
                        )
                    )
    for j, zone in enumerate(scene.zones):
        if not (
            zone.width_m / 2 <= zone.x <= w - zone.width_m / 2
            and zone.height_m / 2 <= zone.y <= h - zone.height_m / 2
        ):
            problems.append(
                (("zones", j), f"zone '{zone.id}' is not inside the {w:g} x {h:g} m table")
            )
    for loc, name, poly in bodies:
        if any(not (-1e-9 <= px <= w + 1e-9 and -1e-9 <= py <= h + 1e-9) for px, py in poly):
            problems.append(((*loc, "x"), f"{name} is outside the {w:g} x {h:g} m table"))
    for a in range(len(bodies)):
        for b in range(a + 1, len(bodies)):
            if _overlap(bodies[a][2], bodies[b][2]):
                problems.append(((*bodies[b][0], "x"), f"{bodies[b][1]} overlaps {bodies[a][1]}"))
    return problems


def check_scene(scene: Scene, doc: Any = None, filename: str = "<scene>") -> None:
    """Raise :class:`SceneFileError` listing every semantic problem, each at its line."""
    problems = semantic_problems(scene)
    if not problems:
        return
    diags = []
    for loc, message in problems:
        line, col = node_position(doc, loc) if doc is not None else (1, 1)
        diags.append(Diagnostic(filename, line, col, format_loc(loc), message))
    raise SceneFileError([str(d) for d in sorted(diags, key=lambda d: (d.line, d.col))])


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and check a scene file; every problem is reported as ``file:line:col: field: msg``."""
    scene, doc = load_model(path, Scene, SceneFileError)
    check_scene(scene, doc, str(path))
    return scene


def scene_to_yaml(scene: Scene) -> str:
    """The scene as YAML text (defaults left out)."""
    return dump_yaml_text(model_to_yaml_tree(scene), header="lfdc scene (units: m, kg, s, rad)")


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> Path:
    """Check, then write atomically; an impossible scene is never written."""
    check_scene(scene, None, str(path))
    atomic_write_text(path, scene_to_yaml(scene))
    return Path(path)
