"""``compile_video``: a demonstration video in, a checked task graph out.

video -> tracks (vision) -> signals -> interaction keypoints -> robot segments -> labels
(decision tree) -> roles, goals, keypoints, edges -> TaskGraph. Every stage's artefact is
kept on the result, so a stage can be inspected or rerun alone.
"""

from __future__ import annotations

import hashlib
import importlib
import os
import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import lfdc
from lfdc.dsl.header import CompileSettings, SourceDemo
from lfdc.errors import CompileError, TaskFileError

if TYPE_CHECKING:
    from lfdc.compiler import classifier as clf
    from lfdc.compiler.keypoints import DemoKeypoint
    from lfdc.compiler.segments import RobotSegment
    from lfdc.compiler.signals import Signals
    from lfdc.compiler.task_builder import Inferred
    from lfdc.compiler.tracks import Tracks
    from lfdc.compiler.vision.profile import CameraProfile
    from lfdc.dsl.graph import TaskGraph
    from lfdc.skills_lib.registry import SkillRegistry

# What compiling needs after tracking, imported while the video is tracked (see
# :func:`compile_video`): on a slow machine they take a second or more to import.
LATER_STAGES = (
    "scipy.ndimage",  # the tracker's heading smoothing, at the end of tracking
    "lfdc.compiler.classifier",
    "lfdc.compiler.inference",
    "lfdc.compiler.keypoints",
    "lfdc.dsl.taskfile",
    "lfdc.skills_lib.registry",
    "lfdc.sim.families",  # the task-file check's family list
)

Progress = Callable[[int, int], None]


@dataclass
class CompileResult:
    """Every artefact of one compile."""

    task: TaskGraph
    tracks: Tracks
    signals: Signals
    keypoints: list[DemoKeypoint]
    segments: list[RobotSegment]  # labelled and merged, per demo robot
    inferred: Inferred  # holds the comment written above each segment

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the task file (atomically, with a comment above every segment)."""
        from lfdc.dsl.taskfile import save_task

        header = (
            f"Compiled by lfdc {lfdc.__version__} from {self.task.source.video if self.task.source else '?'}.\n"
            "Edit freely; check with `lfdc validate`."
        )
        return save_task(self.task, path, header=header, segment_comments=self.inferred.comments)


def file_sha256(path: str | os.PathLike[str]) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def compile_tracks(
    tracks: Tracks,
    *,
    video: str | os.PathLike[str],
    settings: CompileSettings | None = None,
    classifier: clf.SegmentClassifier | None = None,
    registry: SkillRegistry | None = None,
    name: str | None = None,
) -> CompileResult:
    """Everything after vision: tracks -> task graph."""
    from lfdc.compiler import classifier as clf
    from lfdc.compiler.inference import infer_task
    from lfdc.compiler.keypoints import find_keypoints
    from lfdc.compiler.segments import RobotSegment, merge_labelled, robot_segments
    from lfdc.compiler.signals import compute_signals
    from lfdc.dsl.graph import TaskGraph
    from lfdc.dsl.taskfile import semantic_diagnostics
    from lfdc.skills_lib.registry import default_registry

    cfg = settings or CompileSettings()
    model = classifier or clf.load()
    reg = registry or default_registry()
    cfg = cfg.model_copy(update={"classifier": model.id})
    sig = compute_signals(tracks, cfg)
    keypoints = find_keypoints(sig)
    pieces = robot_segments(sig, keypoints, cfg.min_event_frames)
    labels = model.predict(pieces)
    labelled = [
        RobotSegment(p.robot, p.start, p.end, p.target, p.features, label)
        for p, label in zip(pieces, labels, strict=True)
    ]
    segments = merge_labelled(labelled, sig)
    inferred = infer_task(tracks, sig, keypoints, segments, reg)
    if not inferred.segments:
        seen = ", ".join(f"{o.colour} {o.shape}" for o in tracks.objects) or "no objects"
        raise CompileError(
            f"{video}: the robots' movements make no task (no segment about any "
            f"tracked object; tracked: {seen}); check the object table's colours and shapes"
        )
    source = SourceDemo(
        video=Path(video).name,
        sha256=file_sha256(video),
        fps=tracks.fps,
        frame_count=tracks.frame_count,
        image_size=tracks.image_size,
        homography=tuple(tuple(float(v) for v in row) for row in tracks.homography),  # type: ignore[arg-type]
        camera_profile=tracks.profile_name or "sim_overhead",
    )
    task_name = name or (inferred.family or Path(video).stem).replace("-", "_").replace(".", "_")
    if not task_name[0].isalpha():
        task_name = f"task_{task_name}"
    task = TaskGraph(
        task=task_name,
        family=inferred.family,  # type: ignore[arg-type]
        description=f"Compiled from {Path(video).name}: {len(inferred.segments)} segments, {len(inferred.keypoints)} keypoints.",
        source=source,
        compiled_with=cfg,
        entities=inferred.entities,
        keypoints=inferred.keypoints,
        segments=inferred.segments,
        edges=inferred.edges,
        learn=inferred.learn,
    )
    problems = semantic_diagnostics("<compiled>", {}, task, reg)
    if problems:  # the compiler must never write a file `lfdc validate` rejects
        raise TaskFileError(
            [
                f"compiled task does not validate ({p.field}: {p.message}); this is a bug in lfdc"
                for p in problems
            ]
        )
    return CompileResult(task, tracks, sig, keypoints, segments, inferred)


def compile_video(
    video: str | os.PathLike[str],
    *,
    profile: CameraProfile | None = None,
    settings: CompileSettings | None = None,
    classifier: clf.SegmentClassifier | None = None,
    registry: SkillRegistry | None = None,
    progress: Progress | None = None,
    name: str | None = None,
) -> CompileResult:
    """Compile a demonstration video into a task graph (reads pixels only)."""
    from lfdc.compiler.vision.pipeline import track_video
    from lfdc.compiler.vision.profile import CameraProfile, default_profile

    prof = profile if isinstance(profile, CameraProfile) else default_profile()
    tracks = track_video(video, prof, progress=_importing_later_stages(progress))
    if settings is None:  # the profile says how big its robots are
        settings = CompileSettings(robot_size_m=prof.robots.body_size_m)
    return compile_tracks(
        tracks, video=video, settings=settings, classifier=classifier, registry=registry, name=name
    )


def _importing_later_stages(progress: Progress | None) -> Progress:
    """``progress``, which also starts importing :data:`LATER_STAGES` in a thread once the
    first frame is tracked: after the object detector's process is forked (a fork while
    another thread holds an import lock could leave the child waiting on it forever)."""
    started = False

    def report(done: int, total: int) -> None:
        nonlocal started
        if not started:
            started = True
            threading.Thread(target=_import_quietly, name="lfdc-imports", daemon=True).start()
        if progress is not None:
            progress(done, total)

    return report


def _import_quietly() -> None:
    """Import :data:`LATER_STAGES`; a failure is left for the real import to report."""
    for name in LATER_STAGES:
        try:
            importlib.import_module(name)
        except Exception:  # the compile's own import raises it again
            return
