"""What a stored skill is: its manifest, and the check that its files are the ones it names.

A skill folder holds ``manifest.json`` (a :class:`SkillManifest`) beside its files; the
manifest lists the sha256 of every other file, so a tampered, truncated or half-copied
skill is refused before any of it is used (SB3's save format checks its spaces the same way).
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path, PurePosixPath
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from lfdc.errors import LfdcError
from lfdc.jsonfile import load_json_model
from lfdc.robot import MAX_ROBOTS

MANIFEST_FILE = "manifest.json"
# Skill names follow the registry's ids (``name@version``).
NAME_PATTERN = r"^[a-z][a-z0-9_]*$"
SHA256_PATTERN = r"^[0-9a-f]{64}$"
# The manifest layout's own version: a reader refuses layouts newer than it knows.
MANIFEST_FORMAT = 1
# Libraries whose versions decide whether a stored skill still loads and behaves the same.
RECORDED_LIBRARIES = (
    "lfdc",
    "numpy",
    "torch",
    "stable-baselines3",
    "gymnasium",
    "scikit-learn",
    "opencv-python-headless",
    "pymunk",
)
HASH_CHUNK_BYTES = 1 << 20  # read files a MiB at a time: policies may be large
# Highest version a store keeps: far more than any skill is relearned, and a ref stays short.
MAX_VERSION = 1_000_000
# Largest dimension of a policy's observation or action space: far past any lfdc env.
MAX_SPACE_DIM = 100_000
# Integers in metrics and details stay within what every JSON reader holds exactly (int64).
MAX_JSON_INT = 2**63 - 1


class SkillStoreError(LfdcError):
    """A skill store operation a user asked for cannot be done."""


class SkillIntegrityError(SkillStoreError):
    """A stored skill's files are not the ones its manifest names (tampered, truncated, half-copied)."""


class SkillSignature(BaseModel):
    """What a skill accepts: the registry's :class:`~lfdc.skills_lib.registry.SkillSpec` fields."""

    model_config = ConfigDict(extra="forbid")

    goal_types: list[str] = Field(default_factory=list)
    robots_min: int = Field(default=1, ge=1, le=MAX_ROBOTS)
    robots_max: int | None = Field(default=None, ge=1, le=MAX_ROBOTS)
    # Kinds of entity (object, zone, role, frame, table) the goal may name; None: any.
    entity_kinds: list[str] | None = None
    roles: list[str] = Field(default_factory=list)
    per_robot: bool = False

    @model_validator(mode="after")
    def _robot_range(self) -> SkillSignature:
        if self.robots_max is not None and self.robots_max < self.robots_min:
            raise ValueError(f"robots_max {self.robots_max} is below robots_min {self.robots_min}")
        return self


class SpaceSpec(BaseModel):
    """An observation or action space, enough to check a policy against its env before use."""

    model_config = ConfigDict(extra="forbid")

    shape: list[int] = Field(max_length=8)
    dtype: str = "float32"
    low: float | list[float] | None = None
    high: float | list[float] | None = None
    description: str = ""

    @field_validator("shape")
    @classmethod
    def _positive_dims(cls, shape: list[int]) -> list[int]:
        if any(not 1 <= dim <= MAX_SPACE_DIM for dim in shape):
            raise ValueError(f"shape {shape}: each dimension must be in [1, {MAX_SPACE_DIM}]")
        return shape

    @field_validator("low", "high")
    @classmethod
    def _finite_bounds(cls, bound: float | list[float] | None) -> float | list[float] | None:
        values = bound if isinstance(bound, list) else [] if bound is None else [bound]
        if not all(math.isfinite(v) for v in values):
            raise ValueError("space bounds must be finite numbers")
        return bound


class DemoRecord(BaseModel):
    """A demonstration a skill was learned from, by content hash (the path is only a hint)."""

    model_config = ConfigDict(extra="forbid")

    path: str
    sha256: str = Field(pattern=SHA256_PATTERN)


class SkillManifest(BaseModel):
    """``manifest.json`` of a stored skill. ``version=None``: the store picks the next free one."""

    model_config = ConfigDict(extra="forbid")

    format: int = Field(default=MANIFEST_FORMAT, ge=1, le=MANIFEST_FORMAT)
    name: str = Field(pattern=NAME_PATTERN)
    version: int | None = Field(default=None, ge=1, le=MAX_VERSION)
    kind: Literal["pd", "learned", "classifier"]
    description: str = ""
    signature: SkillSignature = Field(default_factory=SkillSignature)
    observation: SpaceSpec | None = None
    action: SpaceSpec | None = None
    demos: list[DemoRecord] = Field(default_factory=list)
    metrics: dict[str, Any] = Field(default_factory=dict)
    library_versions: dict[str, str] = Field(default_factory=dict)
    created_utc: str | None = None
    # Anything else the skill's owner wants kept (training settings, reward weights).
    details: dict[str, Any] = Field(default_factory=dict)
    files: dict[str, str] = Field(default_factory=dict)

    @field_validator("files")
    @classmethod
    def _files_are_relative_hashes(cls, files: dict[str, str]) -> dict[str, str]:
        for rel, digest in files.items():
            problem = relative_path_problem(rel)
            if problem:
                raise ValueError(f"file '{rel}': {problem}")
            if rel == MANIFEST_FILE:
                raise ValueError(f"file '{rel}': the manifest does not hash itself")
            if not _is_sha256(digest):
                raise ValueError(f"file '{rel}': '{digest}' is not a sha256 hex digest")
        return dict(sorted(files.items()))

    @field_validator("metrics", "details")
    @classmethod
    def _plain_json(cls, value: dict[str, Any]) -> dict[str, Any]:
        problem = json_value_problem(value)
        if problem:
            raise ValueError(problem)
        return value

    @property
    def ref(self) -> str:
        return f"{self.name}@{self.version}"

    def to_json(self) -> str:
        return json.dumps(self.model_dump(mode="json"), indent=2, sort_keys=True) + "\n"


def json_value_problem(value: object, where: str = "") -> str | None:
    """Why ``value`` is not plain JSON every reader takes (None: it is): no NaN or infinity,
    integers within int64. A metric of NaN would print as 'nan' and break ``--json``."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return None
    if isinstance(value, float):
        return (
            None if math.isfinite(value) else f"{where or 'value'}: {value} is not a finite number"
        )
    if isinstance(value, int):
        return None if abs(value) <= MAX_JSON_INT else f"{where or 'value'}: integer out of range"
    if isinstance(value, dict):
        items: list[tuple[object, object]] = list(value.items())
    elif isinstance(value, list | tuple):
        items = list(enumerate(value))
    else:
        return None  # what JSON cannot hold at all, writing the manifest refuses
    for key, item in items:
        problem = json_value_problem(item, f"{where}.{key}" if where else str(key))
        if problem:
            return problem
    return None


def _is_sha256(text: str) -> bool:
    return len(text) == 64 and all(c in "0123456789abcdef" for c in text)


def relative_path_problem(rel: str) -> str | None:
    """Why ``rel`` is not a plain relative path inside a skill folder (None: it is)."""
    path = PurePosixPath(rel)
    if not rel or path.is_absolute() or rel.startswith("/"):
        return "absolute or empty path"
    if any(part in ("..", ".", "") for part in rel.split("/")):
        return "path with '..' or '.' parts"
    if "\\" in rel:
        return "path with a backslash"
    return None


def sha256_file(path: Path) -> str:
    with path.open("rb") as fh:
        return hashlib.file_digest(fh, "sha256").hexdigest()


def hash_folder(folder: Path) -> dict[str, str]:
    """{relative posix path: sha256} of every file below ``folder`` but its manifest.

    Symbolic links and other non-regular files are refused: a skill is plain files.
    """
    files: dict[str, str] = {}
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if path.is_symlink() or not (path.is_file() or path.is_dir()):
            raise SkillStoreError(f"{path}: not a plain file (a skill holds only plain files)")
        if path.is_file() and rel != MANIFEST_FILE:
            files[rel] = sha256_file(path)
    return files


def library_versions() -> dict[str, str]:
    """Installed versions of the libraries a stored skill depends on (metadata only, no imports)."""
    found = {"python": platform.python_version()}
    for name in RECORDED_LIBRARIES:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return found


def utc_now() -> str:
    return datetime.now(UTC).replace(microsecond=0).isoformat()


def read_manifest(folder: Path) -> SkillManifest:
    """Parse ``folder/manifest.json``, with one message naming the file on any problem."""
    path = folder / MANIFEST_FILE
    if not path.exists() and not path.is_symlink():
        raise SkillIntegrityError(f"{path}: missing (a half-copied or damaged skill folder)")
    if path.is_symlink():
        raise SkillIntegrityError(
            f"{path}: a link, not a plain file (a skill holds only plain files)"
        )
    return load_json_model(SkillManifest, path, SkillIntegrityError)


def file_problems(folder: Path, files: dict[str, str], *, shown_as: str | None = None) -> list[str]:
    """What differs between ``folder`` and the manifest's ``files`` (empty: identical).

    ``shown_as`` replaces the folder in messages (an archive's name instead of a staging folder).
    """
    prefix = shown_as if shown_as is not None else str(folder)
    problems = []
    for rel, expected in files.items():
        path = folder / rel
        if path.is_symlink() or not path.is_file():
            problems.append(f"{prefix}/{rel}: missing file (the manifest lists it)")
            continue
        try:
            actual = sha256_file(path)
        except OSError as exc:
            problems.append(f"{prefix}/{rel}: cannot read: {exc.strerror or exc}")
            continue
        if actual != expected:
            size = path.stat().st_size
            problems.append(
                f"{prefix}/{rel}: sha256 differs (expected {expected}, actual {actual}; {size} bytes)"
            )
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder).as_posix()
        if rel == MANIFEST_FILE or rel in files or (path.is_dir() and not path.is_symlink()):
            continue
        problems.append(f"{prefix}/{rel}: extra file (not in the manifest)")
    return problems


def verify_skill_folder(folder: Path) -> SkillManifest:
    """The folder's manifest, once every file matches it; else :class:`SkillIntegrityError`.

    A learned skill calls this before loading its policy, so it never runs damaged weights.
    """
    manifest = read_manifest(folder)
    if manifest.version is None:
        raise SkillIntegrityError(f"{folder / MANIFEST_FILE}: version: missing")
    problems = file_problems(folder, manifest.files)
    if problems:
        more = f" (and {len(problems) - 1} more problem(s))" if len(problems) > 1 else ""
        raise SkillIntegrityError(f"skill '{manifest.ref}' refused: {problems[0]}{more}")
    return manifest


@dataclass(frozen=True)
class StoredSkill:
    """A skill in a store (or shipped with lfdc: ``read_only``), with its parsed manifest."""

    name: str
    version: int
    path: Path
    manifest: SkillManifest
    read_only: bool = False

    @property
    def ref(self) -> str:
        return f"{self.name}@{self.version}"
