"""Tracks: the vision stage's artefact, what every robot and object did in every frame.

Saved as one ``.npz`` archive: the per-frame arrays, plus a JSON header (version, source,
fps, homography, one record per track) stored as a byte array, so a later stage (or a bug
report) can reload exactly what the tracker saw without decoding the video again.
"""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, Literal

import numpy as np

from lfdc.errors import FileFormatError
from lfdc.files import atomic_write_bytes

FORMAT = "lfdc.tracks"
FORMAT_VERSION = 1

ObjectKind = Literal["object", "zone", "intruder", "leader"]
OBJECT_SERIES = ("x", "y", "theta", "observed", "partial", "valid", "occluded")


def _f64(a: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {arr.shape}")
    arr.setflags(write=False)
    return arr


def _bool(a: Any, n: int, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=bool)
    if arr.shape != (n,):
        raise ValueError(f"{name}: expected shape ({n},), got {arr.shape}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class RobotTrack:
    """One robot, by marker id. Arrays have one entry per frame.

    ``observed``: the marker was detected in that frame. ``valid``: observed, or bridged
    across a short dropout by interpolation. Values where ``valid`` is False are NaN.
    """

    robot_id: int
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    observed: np.ndarray
    valid: np.ndarray

    def __post_init__(self) -> None:
        n = len(np.asarray(self.x))
        for name in ("x", "y", "theta"):
            object.__setattr__(self, name, _f64(getattr(self, name), n, name))
        for name in ("observed", "valid"):
            object.__setattr__(self, name, _bool(getattr(self, name), n, name))


@dataclass(frozen=True)
class ObjectTrack:
    """One object or goal zone.

    ``theta`` is the footprint orientation, defined up to ``symmetry_rad`` (pi/2 for a
    square box, 2 pi/3 for a triangle, 2 pi once a painted mark fixes it) and NaN for
    cylinders. ``size_m``: objects (long side, short side) of the footprint (side of a box
    or triangle, diameter of a cylinder); zones (extent along theta, extent across), theta
    in [-pi/4, pi/4), so an axis-aligned zone reads (x extent, y extent). A zone's size is
    its pale fill's plus the profile's ``zones.border_m`` (a painted outline) each side.
    ``partial``: seen only in part
    (a hand or a robot covers it); its position then leans on the motion filter.
    ``occluded``: not seen, or seen in part, because an occluder (a hand) covered it; such
    frames are held or bridged and stay valid however long the hide. Zones are static: one
    position, repeated in every frame, all valid.
    """

    track_id: int
    kind: ObjectKind
    colour: str
    shape: str
    size_m: tuple[float, float]
    symmetry_rad: float
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    observed: np.ndarray
    partial: np.ndarray
    valid: np.ndarray
    occluded: np.ndarray | None = None  # None: never (all False)

    def __post_init__(self) -> None:
        n = len(np.asarray(self.x))
        for name in ("x", "y", "theta"):
            object.__setattr__(self, name, _f64(getattr(self, name), n, name))
        if self.occluded is None:
            object.__setattr__(self, "occluded", np.zeros(n, dtype=bool))
        for name in ("observed", "partial", "valid", "occluded"):
            object.__setattr__(self, name, _bool(getattr(self, name), n, name))
        object.__setattr__(self, "size_m", (float(self.size_m[0]), float(self.size_m[1])))


@dataclass(frozen=True)
class FrameQuality:
    """Per-frame bookkeeping: what was searched, what was found, what was hidden."""

    full_search: np.ndarray  # bool: the whole frame was searched for markers
    corners_seen: np.ndarray  # int: corner markers found (-1: not searched)
    robots_observed: np.ndarray  # int
    objects_observed: np.ndarray  # int (fully visible)
    objects_partial: np.ndarray  # int (partly hidden)
    tracks_missing: np.ndarray  # int: live tracks with no detection in this frame
    # int: table cells (OccluderSpec.cell_m square) an occluder covers; None: none anywhere
    occluder_cells: np.ndarray | None = None

    def __post_init__(self) -> None:
        n = len(np.asarray(self.full_search))
        object.__setattr__(self, "full_search", _bool(self.full_search, n, "full_search"))
        if self.occluder_cells is None:
            object.__setattr__(self, "occluder_cells", np.zeros(n, dtype=np.int32))
        for name in FrameQuality.names()[1:]:
            arr = np.asarray(getattr(self, name), dtype=np.int32)
            if arr.shape != (n,):
                raise ValueError(f"{name}: expected shape ({n},), got {arr.shape}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    @staticmethod
    def names() -> tuple[str, ...]:
        """The per-frame series, in declaration order (``full_search`` first)."""
        return tuple(f.name for f in fields(FrameQuality))

    @property
    def occluded(self) -> np.ndarray:
        """Frames where something tracked was hidden, wholly or in part."""
        return (self.objects_partial > 0) | (self.tracks_missing > 0)


@dataclass(frozen=True)
class Tracks:
    """Everything the vision stage saw in one video, in table metres and radians."""

    source: str
    fps: float
    frame_count: int
    image_size: tuple[int, int]  # (width, height) px
    table_size_m: tuple[float, float]
    homography: np.ndarray  # 3x3, pixel -> table metres
    robots: tuple[RobotTrack, ...]
    objects: tuple[ObjectTrack, ...]
    quality: FrameQuality
    profile_name: str = ""
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        h = np.asarray(self.homography, dtype=np.float64)
        if h.shape != (3, 3):
            raise ValueError(f"homography: expected a 3x3 matrix, got {h.shape}")
        h.setflags(write=False)
        object.__setattr__(self, "homography", h)
        object.__setattr__(self, "robots", tuple(self.robots))
        object.__setattr__(self, "objects", tuple(self.objects))
        for t in (*self.robots, *self.objects):
            if t.x.shape[0] != self.frame_count:
                raise ValueError(f"track has {t.x.shape[0]} frames, video has {self.frame_count}")
        if self.quality.full_search.shape[0] != self.frame_count:
            raise ValueError("quality arrays do not match frame_count")

    @property
    def times_s(self) -> np.ndarray:
        """Time of each frame in seconds from the first."""
        return np.arange(self.frame_count, dtype=np.float64) / self.fps

    def robot(self, robot_id: int) -> RobotTrack:
        """The track of robot ``robot_id``; KeyError when it was never seen."""
        for r in self.robots:
            if r.robot_id == robot_id:
                return r
        raise KeyError(
            f"robot {robot_id} not tracked (tracked: {[r.robot_id for r in self.robots]})"
        )

    @property
    def zones(self) -> tuple[ObjectTrack, ...]:
        """The static goal zones."""
        return tuple(o for o in self.objects if o.kind == "zone")

    # --- files ---------------------------------------------------------------------------

    def save(self, path: str | Path) -> Path:
        """Write the archive atomically; returns the path written."""
        arrays: dict[str, np.ndarray] = {"homography": self.homography}
        for name in FrameQuality.names():
            arrays[f"quality/{name}"] = getattr(self.quality, name)
        robots = []
        for i, r in enumerate(self.robots):
            robots.append({"robot_id": r.robot_id})
            for name in ("x", "y", "theta", "observed", "valid"):
                arrays[f"robot{i}/{name}"] = getattr(r, name)
        objects = []
        for i, o in enumerate(self.objects):
            objects.append(
                {
                    "track_id": o.track_id,
                    "kind": o.kind,
                    "colour": o.colour,
                    "shape": o.shape,
                    "size_m": list(o.size_m),
                    "symmetry_rad": o.symmetry_rad,
                }
            )
            for name in OBJECT_SERIES:
                arrays[f"object{i}/{name}"] = getattr(o, name)
        header = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "source": self.source,
            "fps": self.fps,
            "frame_count": self.frame_count,
            "image_size": list(self.image_size),
            "table_size_m": list(self.table_size_m),
            "profile_name": self.profile_name,
            "robots": robots,
            "objects": objects,
            "meta": self.meta,
        }
        arrays["header_json"] = np.frombuffer(
            json.dumps(header, allow_nan=True).encode(), dtype=np.uint8
        )
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)
        atomic_write_bytes(path, buf.getvalue())
        return Path(path)

    @classmethod
    def load(cls, path: str | Path) -> Tracks:
        """Read an archive written by :meth:`save`; a damaged or foreign file raises FileFormatError."""
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except FileNotFoundError:
            raise FileFormatError([f"{p}: no such tracks file"]) from None
        except Exception as exc:
            raise FileFormatError([f"{p}: not a tracks archive: {exc}"]) from None
        try:
            header = json.loads(arrays["header_json"].tobytes().decode())
            if header.get("format") != FORMAT:
                raise ValueError(f"format is {header.get('format')!r}, expected {FORMAT!r}")
            if int(header.get("version", 0)) > FORMAT_VERSION:
                raise ValueError(
                    f"version {header['version']} is newer than this lfdc reads ({FORMAT_VERSION})"
                )
            q = FrameQuality(
                **{k.split("/", 1)[1]: v for k, v in arrays.items() if k.startswith("quality/")}
            )
            robots = tuple(
                RobotTrack(
                    robot_id=int(r["robot_id"]),
                    **{
                        n: arrays[f"robot{i}/{n}"] for n in ("x", "y", "theta", "observed", "valid")
                    },
                )
                for i, r in enumerate(header["robots"])
            )
            objects = tuple(
                ObjectTrack(
                    track_id=int(o["track_id"]),
                    kind=o["kind"],
                    colour=o["colour"],
                    shape=o["shape"],
                    size_m=tuple(o["size_m"]),
                    symmetry_rad=float(o["symmetry_rad"]),
                    # Archives from before occluders lack that series: None reads all False.
                    **{n: arrays.get(f"object{i}/{n}") for n in OBJECT_SERIES},
                )
                for i, o in enumerate(header["objects"])
            )
            return cls(
                source=header["source"],
                fps=float(header["fps"]),
                frame_count=int(header["frame_count"]),
                image_size=(int(header["image_size"][0]), int(header["image_size"][1])),
                table_size_m=(float(header["table_size_m"][0]), float(header["table_size_m"][1])),
                homography=arrays["homography"],
                robots=robots,
                objects=objects,
                quality=q,
                profile_name=header.get("profile_name", ""),
                meta=header.get("meta", {}),
            )
        except (KeyError, ValueError, TypeError) as exc:
            raise FileFormatError([f"{p}: damaged tracks archive: {exc}"]) from None


def lead_in_frames(fps: float) -> int:
    """Frames at a video's start (half a second) in which what is first seen was there all
    along: the camera began on it, or a hand was lifting off it. An appearance that early
    cannot be told from either, so none is made of it."""
    return max(1, int(fps * 0.5))
