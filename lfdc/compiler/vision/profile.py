"""Camera and object profiles: what a lab's setup looks like, as small YAML files.

The tracker hard-codes nothing about a setup. The marker dictionary, marker sizes, the
table and where its corner markers sit, and the colours and shapes objects come in are
all read from a :class:`CameraProfile` (and the :class:`ObjectProfile` table it names),
so footage from another lab needs a new YAML file, not new code.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import Field, model_validator

from lfdc.dsl.vocab import ColourName, StrictModel
from lfdc.dsl.yamlio import load_model
from lfdc.errors import FileFormatError
from lfdc.robot import DEFAULT_ROBOT

PROFILES_DIR = Path(__file__).resolve().parents[1] / "profiles"
DEFAULT_PROFILE_PATH = PROFILES_DIR / "sim_overhead.yaml"

CornerName = Literal["lower_left", "lower_right", "upper_right", "upper_left"]
CORNER_NAMES: tuple[CornerName, ...] = ("lower_left", "lower_right", "upper_right", "upper_left")


class ProfileError(FileFormatError):
    """A camera or object profile is malformed."""


# --- objects ----------------------------------------------------------------------------


class HsvRange(StrictModel):
    """HSV thresholds of one colour, in OpenCV units (H 0..179, S and V 0..255).

    ``hue`` is a list of closed intervals so red can wrap around 0.
    """

    hue: list[tuple[int, int]] = Field(min_length=1)
    sat: tuple[int, int] = (110, 255)
    val: tuple[int, int] = (50, 255)

    @model_validator(mode="after")
    def _check(self) -> HsvRange:
        for lo, hi in self.hue:
            if not 0 <= lo <= hi <= 179:
                raise ValueError(f"hue interval [{lo}, {hi}] must lie in 0..179, low <= high")
        for name, (lo, hi) in (("sat", self.sat), ("val", self.val)):
            if not 0 <= lo <= hi <= 255:
                raise ValueError(f"{name} interval [{lo}, {hi}] must lie in 0..255, low <= high")
        return self


class ShapeClass(StrictModel):
    """A shape class and the geometric template that recognises it from above."""

    template: Literal["rectangle", "circle", "triangle"]
    # Contour area / template area below this is "not this shape" (partly hidden or noise).
    min_fill: float = Field(0.8, gt=0.0, le=1.0)


class ZoneRule(StrictModel):
    """How a flat goal zone differs from an object: paler paint and a larger footprint."""

    sat: tuple[int, int] = (35, 140)
    val: tuple[int, int] = (60, 255)
    min_side_m: float = Field(0.06, gt=0.0)
    # Mask pixels / contour area; a pale blur ring around an object fills far less.
    min_fill: float = Field(0.45, gt=0.0, le=1.0)
    # Width of a border painted at full colour around the pale fill (added to each side
    # of the pale fill's size; the border is not thresholded with the fill, so that an
    # object of the zone's colour touching it does not merge into the zone).
    border_m: float = Field(0.0, ge=0.0)
    # Saturation from which that border is told from its blur halo. When set, a zone's
    # size is measured to the border's outer edge, found around the pale fill (blur and
    # uneven light move the pale/border boundary, never the outer edge); ``border_m``
    # then only serves when no border is found.
    outline_sat_min: int | None = Field(None, ge=0, le=255)


class SpecialKind(StrictModel):
    """An object that plays a role (``intruder``, ``leader``), recognised by colour and shape."""

    colour: ColourName
    shape: str | None = None
    kind: Literal["intruder", "leader"]


class ObjectProfile(StrictModel):
    """The editable table of colours and shapes; add a row to recognise a new object."""

    colours: dict[ColourName, HsvRange] = Field(min_length=1)
    shapes: dict[str, ShapeClass] = Field(min_length=1)
    zones: ZoneRule = ZoneRule()
    special: list[SpecialKind] = Field(default_factory=list)
    min_side_m: float = Field(0.012, gt=0.0)
    max_side_m: float = Field(0.25, gt=0.0)
    # For objects with too little colour contrast to the table to find their edge at half
    # contrast: how far (full-resolution px) their colour masks reach past the true edge.
    edge_dilation_px: float = Field(0.0, ge=-2.0, le=2.0)

    @model_validator(mode="after")
    def _check(self) -> ObjectProfile:
        for i, sp in enumerate(self.special):
            if sp.colour not in self.colours:
                raise ValueError(f"special[{i}].colour '{sp.colour}' is not in colours")
            if sp.shape is not None and sp.shape not in self.shapes:
                raise ValueError(f"special[{i}].shape '{sp.shape}' is not in shapes")
        return self


# --- camera -----------------------------------------------------------------------------


class TableSpec(StrictModel):
    """The table's size; its lower-left corner (as seen in the image) is the origin."""

    width_m: float = Field(gt=0.0)
    height_m: float = Field(gt=0.0)


class ArucoSpec(StrictModel):
    """Marker dictionary and detector tuning (see FINDINGS.md for the small-marker numbers)."""

    # An OpenCV name (DICT_4X4_50, DICT_6X6_250, ...) or a path to a dictionary file that
    # cv2.aruco.Dictionary.readDictionary reads (relative to the profile's folder).
    dictionary: str = "DICT_4X4_50"
    corner_refinement: Literal["none", "subpix", "contour", "apriltag"] = "subpix"
    perspective_remove_ignored_margin_per_cell: float = Field(0.3, ge=0.0, lt=0.5)
    error_correction_rate: float = Field(1.0, ge=0.0, le=1.0)
    adaptive_thresh_win_size_min: int = Field(3, ge=3)
    adaptive_thresh_win_size_max: int = Field(23, ge=3)
    adaptive_thresh_win_size_step: int = Field(10, ge=1)
    min_marker_perimeter_rate: float = Field(0.03, gt=0.0)


class CornerMarkers(StrictModel):
    """The four table-corner markers: ids, side and how far their centres sit from the edges."""

    ids: dict[CornerName, int]
    size_m: float = Field(gt=0.0)
    inset_m: float = Field(gt=0.0)

    @model_validator(mode="after")
    def _check(self) -> CornerMarkers:
        missing = [c for c in CORNER_NAMES if c not in self.ids]
        if missing:
            raise ValueError(f"ids: missing corner(s) {', '.join(missing)}")
        if len(set(self.ids.values())) != 4:
            raise ValueError("ids: the four corner markers need four different ids")
        return self


class RobotMarkers(StrictModel):
    """The robots: marker id = robot id, the marker's top edge points forward, and the
    square body under it (another lab's robots: edit these)."""

    id_min: int = Field(0, ge=0)
    id_max: int = Field(39, ge=0)
    size_m: float = Field(0.03, gt=0.0, description="side of the ArUco marker on top")
    body_size_m: float = Field(
        DEFAULT_ROBOT.size_m,
        gt=0.0,
        description="side of the square body (contacts are its edges')",
    )


class HomographySpec(StrictModel):
    """Where the pixel -> table map comes from.

    ``static``: the camera is fixed; the map is the element-wise median of per-frame fits over
    the first ``warmup_frames`` frames that show all four corner markers (robust to a hand
    passing by, cheap afterwards). ``per_frame``: the camera may move; every frame that
    shows all four markers refits, smoothed exponentially. ``calibration_file`` (JSON or
    YAML with a 3x3 ``homography`` pixel -> table metres) skips marker fitting altogether.
    """

    mode: Literal["static", "per_frame"] = "static"
    warmup_frames: int = Field(15, ge=1)
    smoothing: float = Field(0.2, gt=0.0, le=1.0)
    calibration_file: str | None = None
    max_reprojection_px: float = Field(3.0, gt=0.0)


class OccluderSpec(StrictModel):
    """Large untracked things in front of the table (a hand): objects they cover are held.

    See :mod:`lfdc.compiler.vision.occluders`. ``cell_m``: the grid's cell; ``min_chroma``:
    distance in chromaticity (r, g, b over their sum) from the table's colour, and from a
    cell's usual look, that makes it foreign and unusual;
    ``min_area_m2``: the smallest occluder (a hand is ~0.01 m2); ``edge_m``: the rim of the
    table left out (its frame); ``robot_clear_m``: around each robot's marker, its body.
    """

    enabled: bool = True
    # Judge every n-th frame (the frames between take the last judgement): a hand moves a
    # centimetre a frame at most, and a judgement costs ~0.3 ms of the tracker's ~3.
    every_frames: int = Field(2, ge=1)
    cell_m: float = Field(0.01, gt=0.0)
    min_chroma: float = Field(0.05, gt=0.0)
    min_area_m2: float = Field(0.004, gt=0.0)
    edge_m: float = Field(0.02, ge=0.0)
    robot_clear_m: float = Field(0.035, ge=0.0)


class DetectionSpec(StrictModel):
    """The colour-and-shape object detector's thresholds (:mod:`~lfdc.compiler.vision.objects`)."""

    min_blob_px: int = Field(
        4, ge=1, description="fewest working-scale pixels a coloured blob may have"
    )
    min_blob_share: float = Field(
        0.3, gt=0.0, description="share of the smallest object's pixels a blob may have"
    )
    blob_side_slack: float = Field(
        1.3, ge=1.0, description="a blob's box side times this may reach the smallest side"
    )
    min_contour_px: int = Field(
        6, ge=1, description="full-scale pixels an outline's longer side needs at least"
    )
    zone_max_side_ratio: float = Field(
        2.0, ge=1.0, description="a zone may be this many times the largest object side"
    )
    zone_min_rect_fill: float = Field(
        0.5, gt=0.0, le=1.0, description="outline area over its rectangle's of a painted zone"
    )
    outline_min_px: int = Field(
        8, ge=1, description="fewest pixels of a zone's painted outline that size it"
    )
    outline_search_m: float = Field(
        0.004, ge=0.0, description="how far past the border width a zone's outline is looked for"
    )
    outline_tolerance_m: float = Field(
        0.006, ge=0.0, description="outline size off the pale fill's by more: not the outline"
    )
    mark_area_range: tuple[float, float] = Field(
        (0.005, 0.15), description="area of a painted mark's hole over its object's"
    )
    mark_min_offset: float = Field(
        0.1, ge=0.0, description="a mark this far off centre, per object side, gives a heading"
    )
    triangle_below_fill: float = Field(
        0.75, gt=0.0, le=1.0, description="a triangle is looked for below this other fill"
    )
    circle_radius_percentile: int = Field(
        90, ge=1, le=100, description="a round outline's radius: this percentile of its points"
    )
    square_tolerance: float = Field(
        0.12, ge=0.0, description="sides differing by less (of the longer) make a square"
    )
    duplicate_px: float = Field(
        2.0, ge=0.0, description="detections of one colour closer (px) are one blob seen twice"
    )


class TrackingSpec(StrictModel):
    """Tracker settings: search strategy, gating, dropout bridging."""

    full_search_every: int = Field(30, ge=1)
    roi_margin_px: int = Field(28, ge=4)
    max_gap_frames: int = Field(20, ge=0)
    static_gap_tolerance_m: float = Field(0.01, ge=0.0)
    gate_m: float = Field(0.06, gt=0.0)
    min_track_frames: int = Field(8, ge=1)
    max_missed_frames: int = Field(90, ge=1)
    # A detection whose area is below this fraction of its track's usual area is partial
    # (a hand or a robot covers part of it) and is trusted less.
    partial_area_ratio: float = Field(0.85, gt=0.0, le=1.0)
    # Frames either side of a partly hidden run are re-estimated too: the hide starts and
    # ends with notches too small to flag that still pull the centre by a few mm.
    partial_margin_frames: int = Field(3, ge=0)
    object_downscale: int = Field(2, ge=1, le=4)
    # Savitzky-Golay window (frames, odd; 0 = off) for robot headings: a quadratic fit
    # keeps turns and ramps, and halves per-frame corner noise on ~20 px markers.
    heading_smoothing_frames: int = Field(9, ge=0)
    # Zones are static: look for them on every n-th frame only.
    zone_every: int = Field(10, ge=1)
    robot_max_speed_mps: float = Field(
        1.0, gt=0.0, description="a marker further from its robot than this speed allows is misread"
    )
    misread_slack_m: float = Field(
        0.05, ge=0.0, description="distance a sighting may exceed that travel by"
    )
    misread_window_frames: int = Field(
        10, ge=0, description="sightings are checked against the robot's last within this"
    )
    robot_lost_frames: int = Field(
        4, ge=1, description="a robot missed this many frames gets one whole-frame search"
    )
    robot_window_frames: int = Field(
        8, ge=1, description="missed up to this long, its window follows its predicted path"
    )
    robot_window_growth_px: float = Field(
        2.0, ge=0.0, description="a missed robot's window half-side grows this much a frame"
    )
    robot_window_max_half_px: float = Field(
        120.0, gt=0.0, description="largest half-side of a missed robot's window"
    )
    robot_wide_window_every: int = Field(
        4, ge=1, description="missed longer: a wide window around it every n-th frame"
    )
    confirm_hits: int = Field(
        3, ge=1, description="an object track matched this often is confirmed (lives on misses)"
    )
    unconfirmed_max_missed: int = Field(
        2, ge=0, description="an unconfirmed track missed longer than this is dropped"
    )
    reach_per_side: float = Field(
        0.71, gt=0.0, description="centre to corner of an object per side (half a diagonal)"
    )
    first_reach_m: float = Field(
        0.02, gt=0.0, description="an object's reach before any of its areas is known"
    )
    outline_margin_m: float = Field(
        0.004, ge=0.0, description="a sighting this near a zone outline of its colour touches it"
    )
    min_mark_sightings: int = Field(
        3, ge=1, description="sightings of a painted mark that fix an object's heading"
    )
    detection: DetectionSpec = DetectionSpec()
    occluders: OccluderSpec = OccluderSpec()


class CameraProfile(StrictModel):
    """Everything the tracker must know about a camera setup."""

    name: str
    fps_hint: float | None = Field(None, gt=0.0)
    table: TableSpec
    aruco: ArucoSpec = ArucoSpec()
    corner_markers: CornerMarkers
    robots: RobotMarkers = RobotMarkers()
    homography: HomographySpec = HomographySpec()
    tracking: TrackingSpec = TrackingSpec()
    # Path of the object table (relative to the profile's folder), or the table inline.
    objects: str | ObjectProfile = "objects_default.yaml"
    base_dir: str | None = Field(None, description="set on load; resolves relative paths")

    def resolve(self, rel: str) -> Path:
        """A path named in the profile, relative to the folder the profile was loaded from."""
        p = Path(rel)
        if p.is_absolute():
            return p
        return Path(self.base_dir or PROFILES_DIR) / p

    def object_profile(self) -> ObjectProfile:
        """The object table, loading it from its file when the profile names one."""
        if isinstance(self.objects, ObjectProfile):
            return self.objects
        return load_object_profile(self.resolve(self.objects))

    def corner_points_table(self) -> dict[int, list[tuple[float, float]]]:
        """Marker id -> its 4 corners in table metres, OpenCV corner order, upright markers."""
        w, h = self.table.width_m, self.table.height_m
        c, half = self.corner_markers.inset_m, self.corner_markers.size_m / 2
        centres = {
            "lower_left": (c, c),
            "lower_right": (w - c, c),
            "upper_right": (w - c, h - c),
            "upper_left": (c, h - c),
        }
        out: dict[int, list[tuple[float, float]]] = {}
        for name, (cx, cy) in centres.items():
            # Upright: corner 0 top-left, 1 top-right, 2 bottom-right, 3 bottom-left (y up).
            out[self.corner_markers.ids[name]] = [
                (cx - half, cy + half),
                (cx + half, cy + half),
                (cx + half, cy - half),
                (cx - half, cy - half),
            ]
        return out


# Parsed files by (path, mtime, size): ruamel parsing costs ~0.1 s, more than tracking
# a short clip, and the CLI and tests load the same profiles again and again.
_CACHE: dict[tuple[str, int, int, str], StrictModel] = {}


def _load_cached(path: str | Path, model: type[StrictModel]) -> StrictModel:
    p = Path(path).resolve()
    try:
        st = p.stat()
        key = (str(p), st.st_mtime_ns, st.st_size, model.__name__)
    except OSError:
        key = None
    if key is not None and key in _CACHE:
        return _CACHE[key].model_copy(deep=True)
    loaded, _ = load_model(path, model, ProfileError)
    if key is not None:
        _CACHE[key] = loaded.model_copy(deep=True)
    return loaded


def load_object_profile(path: str | Path) -> ObjectProfile:
    """Read an object table; errors name the file, line and column."""
    return _load_cached(path, ObjectProfile)  # type: ignore[return-value]


def load_camera_profile(path: str | Path) -> CameraProfile:
    """Read a camera profile; relative paths inside it resolve against its folder."""
    model: CameraProfile = _load_cached(path, CameraProfile)  # type: ignore[assignment]
    model.base_dir = str(Path(path).resolve().parent)
    return model


def default_profile() -> CameraProfile:
    """The shipped profile of the rendered overhead setup (``sim_overhead.yaml``)."""
    return load_camera_profile(DEFAULT_PROFILE_PATH)
