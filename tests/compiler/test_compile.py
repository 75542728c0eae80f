"""The compiler end to end on recorded demos: real videos, real tracking, the shipped tree.

Ground truth is read here only to score the result, never by the compiler.
"""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from lfdc.compiler import classifier as clf
from lfdc.compiler.compile import CompileResult, compile_tracks, compile_video
from lfdc.dsl.taskfile import load_task, validate_task_file
from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for

# One xdist worker runs this module, so its module fixtures (the compiled demos) are built once.
pytestmark = pytest.mark.xdist_group("test_compile")

SEEDS = {"intruder_attack": 7, "leader_follower": 7, "object_transport": 7}


@pytest.fixture(scope="module")
def compiled(demo_video) -> dict[str, tuple[Path, CompileResult]]:
    out = {}
    for task, seed in SEEDS.items():
        video = demo_video(task, seed)  # recorded once per run, whichever worker asks first
        out[task] = (video, compile_video(video))
    return out


@pytest.mark.parametrize("task", list(SEEDS))
def test_compiled_file_validates_and_reads_back(task: str, compiled: dict, tmp_path: Path) -> None:
    _, result = compiled[task]
    path = result.save(tmp_path / "task.yaml")
    assert validate_task_file(path) == []
    assert load_task(path).task == result.task
    text = path.read_text()
    assert text.startswith("# yaml-language-server: $schema=")
    for seg in result.task.segments:  # every segment says what it does
        assert text.count(f"- id: {seg.id}\n") == 1
        before = text.split(f"- id: {seg.id}\n")[0].rstrip().splitlines()[-1]
        assert before.strip().startswith("#")
    assert result.task.family == task
    frame = {k.id: k.frame for k in result.task.keypoints}
    assert all(frame[s.end] > frame[s.start] for s in result.task.segments)  # none is empty


def test_intruder_ring_goal_is_relative_to_the_intruder(compiled: dict) -> None:
    video, result = compiled["intruder_attack"]
    (seg,) = result.task.segments
    assert seg.goal.type == "formation_ring" and seg.goal.target == "intruder"
    assert abs(seg.goal.radius_m - 0.12) <= 0.01
    (role,) = result.task.entities.roles
    assert role.robots.max is None  # a ring of 3 in the demo may be run by 5
    truth = DemoGroundTruth.load(truth_path_for(video))
    intruder = next(o for o in truth.objects if o.kind == "intruder")
    appear = int(np.argmax(intruder.visible))
    start = next(k for k in result.task.keypoints if k.id == seg.start)
    assert (start.type, start.event) == ("behaviour_trigger", "appear")
    assert abs(start.frame - appear) <= 3


def test_leader_line_goal(compiled: dict) -> None:
    _, result = compiled["leader_follower"]
    (seg,) = result.task.segments
    assert seg.goal.type == "formation_line" and seg.goal.leader == "leader"
    assert abs(seg.goal.spacing_m - 0.08) <= 0.015
    end = next(k for k in result.task.keypoints if k.id == seg.end)
    assert end.type == "boundary"  # held until the end


def test_transport_needs_a_learned_skill(compiled: dict) -> None:
    _, result = compiled["object_transport"]
    labels = [s.label for s in result.task.segments]
    assert labels[0] == "approach" and "transport" in labels and labels[-1] == "retreat"
    assert [spec.skill for spec in result.task.learn] == ["transport@1"]
    transport = next(s for s in result.task.segments if s.label == "transport")
    assert transport.goal.type == "object_pose" and transport.goal.reference == "goal"
    (role,) = result.task.entities.roles
    assert (role.robots.min, role.robots.max) == (2, 2)


def test_classifier_store_is_checked(tmp_path: Path) -> None:
    model = clf.load()
    assert model.id == "segment_skills@7"
    folder = clf.save(model, tmp_path / "c")
    assert clf.load(folder).manifest["labels"] == model.manifest["labels"]
    (folder / "tree.pkl").write_bytes(b"not a tree")
    with pytest.raises(clf.ClassifierError, match="does not match the hash"):
        clf.load(folder)


@pytest.mark.parametrize(
    "content", [b"", b"this is not a video at all" * 100], ids=["empty", "garbage"]
)
def test_unreadable_video_is_one_line_error(tmp_path: Path, content: bytes) -> None:
    video = tmp_path / "bad.mp4"
    video.write_bytes(content)
    out = tmp_path / "task.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "compile", str(video), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and str(video) in proc.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [video]


def _no_markers(path: Path) -> None:
    from lfdc.sim.scripted import write_video

    write_video(path, iter([np.full((480, 640, 3), 128, np.uint8)] * 10), 30)


def _corner_hidden(path: Path) -> None:
    from lfdc.sim.scripted import demo_scene, write_video

    frames = list(demo_scene(n_frames=10, n_robots=2).frames())
    for f in frames:
        f[380:, :120] = 128  # the lower-left corner marker is always covered
    write_video(path, iter(frames), 30)


def _nothing_to_act_on(path: Path) -> None:
    import dataclasses

    from lfdc.sim.scripted import demo_scene

    dataclasses.replace(demo_scene(n_frames=60, n_robots=2), objects=[]).write(path)


def _truncated(path: Path) -> None:
    from lfdc.sim.scripted import demo_scene

    # A filmed scene, not a recorded demo: only the file's bytes matter here.
    video = demo_scene(n_frames=90, n_robots=2).write(path.with_name("full.mp4"))
    data = video.read_bytes()
    path.write_bytes(data[: len(data) // 3])
    video.unlink()


@pytest.mark.parametrize(
    ("make", "says"),
    [
        (_no_markers, "no ArUco markers"),
        (_corner_hidden, "table corner markers"),
        (_nothing_to_act_on, "make no task"),
        (_truncated, ""),
    ],
    ids=["no_markers", "corners_never_seen", "no_objects", "truncated"],
)
def test_bad_video_cli_exit_1_and_no_file(tmp_path: Path, make, says: str) -> None:
    video = tmp_path / "bad.mp4"
    make(video)
    out = tmp_path / "task.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "compile", str(video), "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 1, proc.stdout
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and str(video) in lines[0] and says in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.mp4"]


def test_cli_compile_writes_task_timeline_and_debug_video(compiled: dict, tmp_path: Path) -> None:
    import cv2

    video, _ = compiled["intruder_attack"]
    task, png, dbg = tmp_path / "t.yaml", tmp_path / "tl.png", tmp_path / "dbg.mp4"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "lfdc",
            "compile",
            str(video),
            "-o",
            str(task),
            "--timeline",
            str(png),
            "--debug-video",
            str(dbg),
        ],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    assert validate_task_file(task) == []
    assert png.read_bytes()[:4] == b"\x89PNG"
    cap = cv2.VideoCapture(str(dbg))
    frames = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    cap.release()
    assert frames == DemoGroundTruth.load(truth_path_for(video)).frame_count


@pytest.mark.parametrize(("task", "robots"), [("intruder_attack", 5), ("leader_follower", 4)])
def test_compiled_behaviour_task_runs_on_a_new_scene(
    compiled: dict, task: str, robots: int
) -> None:
    from lfdc.runtime.trial import run_trial
    from lfdc.sim.generate import generate_scene

    _, result = compiled[task]
    trial = run_trial(result.task, generate_scene(task, 4242, robots=robots))
    assert trial.outcome == "success", trial.reason


def test_an_intruder_seen_only_after_the_robots_stopped_still_compiles(compiled: dict) -> None:
    """A trigger seen late (the intruder hidden under a hand until the end) makes a segment
    from the trigger to the demo's end, not an empty one, nor a file that fails validation."""
    video, result = compiled["intruder_attack"]
    tracks = result.tracks
    n = tracks.frame_count
    late = np.arange(n) >= n - 12
    objects = tuple(
        replace(
            o,
            x=np.where(late, o.x, np.nan),
            y=np.where(late, o.y, np.nan),
            theta=np.where(late, o.theta, np.nan),
            observed=o.observed & late,
            partial=o.partial & late,
            valid=o.valid & late,
            occluded=o.occluded & late,
        )
        if o.kind != "zone"
        else o
        for o in tracks.objects
    )
    again = compile_tracks(replace(tracks, objects=objects), video=video)
    (seg,) = again.task.segments
    frame = {k.id: k.frame for k in again.task.keypoints}
    assert n - 1 == frame[seg.end] > frame[seg.start] >= n - 15
    assert validate_task_file(again.save(Path(video).with_name("late.yaml"))) == []


def test_the_camera_profile_says_how_big_the_robots_are(compiled: dict, tmp_path: Path) -> None:
    """Another lab's robots: a larger body in the profile makes every robot-object gap
    smaller by half the difference, and the task file records the size it was compiled with."""
    from lfdc.compiler.vision import default_profile
    from lfdc.robot import DEFAULT_ROBOT

    video, default = compiled["intruder_attack"]
    assert default.task.compiled_with.robot_size_m == DEFAULT_ROBOT.size_m
    profile = default_profile()
    profile.robots.body_size_m = DEFAULT_ROBOT.size_m + 0.01
    bigger = compile_video(video, profile=profile)
    assert bigger.task.compiled_with.robot_size_m == pytest.approx(0.05)
    far = np.isfinite(default.signals.gap) & (default.signals.gap > 0.05)
    shrink = default.signals.gap[far] - bigger.signals.gap[far]
    assert shrink.min() >= 0.005 - 1e-9 and shrink.max() <= 0.005 * math.sqrt(2) + 1e-9
    assert "robot_size_m: 0.05" in bigger.save(tmp_path / "task.yaml").read_text()


def test_a_botched_demo_still_compiles_to_a_valid_file(demo_video, tmp_path: Path) -> None:
    """Rotate seed 1's demonstrator fails (one robot never reaches the box and the turn is
    not finished): the compiler writes what it saw, a one-pusher task with no feature of the
    robot that holds no role, where it used to fail its own check ('this is a bug')."""
    video = demo_video("object_rotate", 1)
    assert not DemoGroundTruth.load(truth_path_for(video)).success
    result = compile_video(video)
    [role] = result.task.entities.roles
    assert role.demo_robots == [0]
    assert {f.robot for kp in result.task.keypoints for f in kp.features} == {0}
    assert validate_task_file(result.save(tmp_path / "t.yaml")) == []
