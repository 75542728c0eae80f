"""Synthetic overhead footage with exact ground truth, drawn to the lab's conventions.

Used by the tests and the benchmark until (and beside) the simulator's own recorder: the
tracker must be checked on pixels whose truth is known to a fraction of a pixel. Markers
are warped into place with sub-pixel corners; objects are polygons filled with exact pixel
coverage (:mod:`lfdc.raster`). Camera effects (noise, blur, uneven light, a hand-sized occluder)
are optional.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from lfdc.compiler.vision.profile import CameraProfile
from lfdc.dsl.vocab import PALETTE_BGR
from lfdc.raster import fill_polygon

TABLE_BGR = (150, 152, 155)
FLOOR_BGR = (50, 50, 50)
SKIN_BGR = (120, 150, 205)
ZONE_OUTLINE_M = 0.004  # as lfdc.sim.camera paints goal zones


@dataclass(frozen=True)
class Effects:
    """Camera effects; zeros mean a clean render."""

    noise_sigma: float = 0.0
    blur_px: int = 0  # odd Gaussian kernel, 0 = none
    uneven_light: float = 0.0  # brightness varies by +/- this fraction across the image
    occluder: bool = False  # a hand-sized blob sweeps across the table


HEAVY = Effects(noise_sigma=6.0, blur_px=3, uneven_light=0.25, occluder=True)


@dataclass
class SynthObject:
    """An object or zone and its pose per frame (arrays of length n)."""

    colour: str
    shape: str  # box | cylinder | triangle
    size_m: float
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    zone: bool = False


@dataclass
class SynthScene:
    """What to draw in each frame, in table metres; ``truth`` serialises it."""

    n_frames: int
    fps: float = 30.0
    image_size: tuple[int, int] = (640, 480)
    px_per_m: float = 700.0
    tilt_px: float = 0.0
    robots: dict[int, np.ndarray] = field(default_factory=dict)  # id -> (n, 3) x, y, theta
    objects: list[SynthObject] = field(default_factory=list)
    effects: Effects = Effects()
    hidden: dict[int, list[int]] = field(default_factory=dict)  # robot id -> frames not drawn
    occluder_path: list[tuple[float, float]] = field(default_factory=list)  # per frame, or empty


def table_to_pixel(scene: SynthScene, table_w: float, table_h: float) -> np.ndarray:
    """The 3x3 map from table metres to pixels (inverse of what the tracker estimates)."""
    w, h = scene.image_size
    s = scene.px_per_m
    u0, v0 = (w - table_w * s) / 2, (h - table_h * s) / 2
    src = np.float32([[0, 0], [table_w, 0], [table_w, table_h], [0, table_h]])
    t = scene.tilt_px
    dst = np.float32(
        [
            [u0 + t, v0 + table_h * s],
            [u0 + table_w * s - t, v0 + table_h * s + t * 0.5],
            [u0 + table_w * s, v0 - t * 0.5],
            [u0, v0],
        ]
    )
    return cv2.getPerspectiveTransform(src, dst).astype(np.float64)


def _map(m: np.ndarray, pts: np.ndarray) -> np.ndarray:
    p = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    d = p @ m[2, :2] + m[2, 2]
    return (p @ m[:2, :2].T + m[:2, 2]) / d[:, None]


class Renderer:
    """Draws frames of a :class:`SynthScene` for one camera profile."""

    def __init__(self, scene: SynthScene, profile: CameraProfile) -> None:
        self.scene = scene
        self.profile = profile
        tw, th = profile.table.width_m, profile.table.height_m
        self.t2p = table_to_pixel(scene, tw, th)
        w, h = scene.image_size
        base = np.empty((h, w, 3), np.uint8)
        base[:] = FLOOR_BGR
        fill_polygon(base, _map(self.t2p, [[0, 0], [tw, 0], [tw, th], [0, th]]), TABLE_BGR)
        dictionary = cv2.aruco.getPredefinedDictionary(getattr(cv2.aruco, profile.aruco.dictionary))
        self._dictionary = dictionary
        self._marker_cache: dict[int, np.ndarray] = {}
        for mid, corners in profile.corner_points_table().items():
            c = np.asarray(corners)
            centre = c.mean(axis=0)
            plate = (c - centre) * (1 + 0.3) + centre
            fill_polygon(base, _map(self.t2p, plate), (255, 255, 255))
            self._warp_marker(base, mid, c)
        self.base = base
        rng = np.random.default_rng(0)
        self._noise = [rng.normal(0, 1, (h, w, 1)).astype(np.float32) for _ in range(8)]
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        light = 1 + scene.effects.uneven_light * (
            0.6 * (xx / w - 0.5) * 2 - 0.4 * (yy / h - 0.5) * 2
        )
        self._light = light[..., None]

    def _marker_img(self, mid: int) -> np.ndarray:
        img = self._marker_cache.get(mid)
        if img is None:
            img = cv2.aruco.generateImageMarker(self._dictionary, mid, 60)
            self._marker_cache[mid] = img
        return img

    def _warp_marker(self, frame: np.ndarray, mid: int, corners_m: np.ndarray) -> None:
        """Paint marker ``mid`` with its 4 corners (OpenCV order) at ``corners_m`` (table)."""
        img = self._marker_img(mid)
        s = img.shape[0]
        dst = _map(self.t2p, corners_m)
        x0, y0 = np.floor(dst.min(axis=0)).astype(int) - 2
        x1, y1 = np.ceil(dst.max(axis=0)).astype(int) + 3
        h, w = frame.shape[:2]
        x0, y0, x1, y1 = max(x0, 0), max(y0, 0), min(x1, w), min(y1, h)
        if x1 <= x0 or y1 <= y0:
            return
        src = np.float32([[-0.5, -0.5], [s - 0.5, -0.5], [s - 0.5, s - 0.5], [-0.5, s - 0.5]])
        m = cv2.getPerspectiveTransform(src, (dst - [x0, y0]).astype(np.float32))
        size = (x1 - x0, y1 - y0)
        warped = cv2.warpPerspective(img, m, size, flags=cv2.INTER_AREA, borderValue=0)
        mask = cv2.warpPerspective(
            np.full_like(img, 255), m, size, flags=cv2.INTER_LINEAR, borderValue=0
        )
        roi = frame[y0:y1, x0:x1]
        a = mask.astype(np.float32)[..., None] / 255
        roi[:] = (roi * (1 - a) + warped[..., None].astype(np.float32) * a).astype(np.uint8)

    def frame(self, i: int) -> np.ndarray:
        """Frame ``i`` as a BGR image."""
        sc, fx = self.scene, self.scene.effects
        img = self.base.copy()
        for o in sorted(sc.objects, key=lambda o: not o.zone):
            colour = PALETTE_BGR[o.colour]
            size = o.size_m
            if o.zone:  # painted as the simulator paints them: a full-colour outline, pale inside
                self._draw_shape(img, o.shape, size, o.x[i], o.y[i], o.theta[i], colour)
                colour = tuple(int(0.5 * c + 0.5 * 255) for c in colour)
                size -= 2 * ZONE_OUTLINE_M
            self._draw_shape(img, o.shape, size, o.x[i], o.y[i], o.theta[i], colour)
        s = self.profile.robots.size_m
        for rid, poses in sc.robots.items():
            if i in sc.hidden.get(rid, ()):
                continue
            x, y, th = poses[i]
            self._draw_shape(img, "cylinder", 0.044, x, y, 0.0, (70, 70, 70))
            self._draw_shape(img, "box", s * 1.3, x, y, th, (255, 255, 255))
            rot = th - math.pi / 2  # marker +y (its top edge) points forward
            local = np.array([[-s / 2, s / 2], [s / 2, s / 2], [s / 2, -s / 2], [-s / 2, -s / 2]])
            c, sn = math.cos(rot), math.sin(rot)
            pts = local @ np.array([[c, sn], [-sn, c]]) + [x, y]
            self._warp_marker(img, rid, pts)
        if fx.occluder and sc.occluder_path:
            ox, oy = sc.occluder_path[i % len(sc.occluder_path)]
            centre = _map(self.t2p, [[ox, oy]])[0]
            axes = (0.045 * sc.px_per_m, 0.07 * sc.px_per_m)
            cv2.ellipse(
                img,
                (centre * 16).astype(np.int32),
                (np.array(axes) * 16).astype(np.int32),
                30,
                0,
                360,
                SKIN_BGR,
                -1,
                cv2.LINE_AA,
                4,
            )
        out = img.astype(np.float32)
        if fx.uneven_light:
            out *= self._light
        if fx.blur_px:
            out = cv2.GaussianBlur(out, (fx.blur_px, fx.blur_px), 0)
        if fx.noise_sigma:
            out += self._noise[i % len(self._noise)] * fx.noise_sigma
        return np.clip(out, 0, 255).astype(np.uint8)

    def _draw_shape(
        self, img: np.ndarray, shape: str, size: float, x: float, y: float, th: float, bgr: tuple
    ) -> None:
        if shape == "cylinder":
            k = np.linspace(0, 2 * math.pi, 48, endpoint=False)
            local = np.column_stack([np.cos(k), np.sin(k)]) * size / 2
        elif shape == "triangle":
            k = np.array([0, 2 * math.pi / 3, 4 * math.pi / 3])
            local = np.column_stack([np.cos(k), np.sin(k)]) * size / math.sqrt(3)
        else:
            local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * size / 2
        c, s = math.cos(th), math.sin(th)
        pts = local @ np.array([[c, s], [-s, c]]) + [x, y]
        fill_polygon(img, _map(self.t2p, pts), bgr)

    def frames(self) -> Iterator[np.ndarray]:
        """All frames in order."""
        for i in range(self.scene.n_frames):
            yield self.frame(i)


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
    effects: Effects = Effects(),
    tilt_px: float = 0.0,
    seed: int = 0,
) -> SynthScene:
    """A small demo: robots on arcs and lines, a pushed box, a cylinder, a triangle, a zone."""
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
    objects = [
        SynthObject(
            "yellow", "box", 0.05, 0.25 + 0.10 * push, np.full(n_frames, 0.45), 0.1 + 0.2 * push
        ),
        SynthObject(
            "blue",
            "cylinder",
            0.045,
            np.full(n_frames, 0.55),
            np.full(n_frames, 0.47),
            np.zeros(n_frames),
        ),
        SynthObject(
            "red",
            "triangle",
            0.05,
            np.full(n_frames, 0.68),
            np.full(n_frames, 0.2),
            np.full(n_frames, 0.3),
        ),
        SynthObject(
            "green",
            "box",
            0.12,
            np.full(n_frames, 0.62),
            np.full(n_frames, 0.45),
            np.zeros(n_frames),
            zone=True,
        ),
    ]
    path = [
        (0.1 + 0.6 * (i / max(n_frames - 1, 1)), 0.3 + 0.1 * math.sin(i / 10))
        for i in range(n_frames)
    ]
    return SynthScene(
        n_frames=n_frames,
        robots=robots,
        objects=objects,
        effects=effects,
        tilt_px=tilt_px,
        occluder_path=path,
    )
