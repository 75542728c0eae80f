"""Demonstrators on the real engine and real OpenCV video: they succeed, videos decode."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from lfdc.sim.camera import project
from lfdc.sim.demonstrators.record import run_demo
from lfdc.sim.families import FAMILIES
from lfdc.sim.generate import generate_scene
from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for

SEEDS = (0, 2, 3, 4)


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("task", FAMILIES.names())
def test_demonstration_succeeds(task: str, seed: int) -> None:
    run = run_demo(generate_scene(task, seed), seed)
    assert run.success, f"{task} seed {seed} failed after {run.world.time_s:.1f} s"
    skills = {s.skill for s in run.recorder.skills}
    assert "approach" in skills


@pytest.mark.slow
@pytest.mark.parametrize("task", FAMILIES.names())
def test_success_rate(task: str) -> None:
    ok = sum(run_demo(generate_scene(task, seed), seed).success for seed in range(16))
    assert ok >= 14, f"{task}: {ok}/16"


def test_demo_is_deterministic() -> None:
    a = run_demo(generate_scene("object_transport", 3), 3).recorder
    b = run_demo(generate_scene("object_transport", 3), 3).recorder
    assert np.array(a.robot_rows).tobytes() == np.array(b.robot_rows).tobytes()
    assert a.skills == b.skills and a.contacts == b.contacts


def test_teleoperator_varies_with_seed() -> None:
    scene = generate_scene("intruder_attack", 1)
    a = run_demo(scene, 1).recorder.robot_rows
    b = run_demo(scene, 2).recorder.robot_rows
    assert len(a) != len(b) or not np.array_equal(np.array(a), np.array(b))


@pytest.fixture(scope="module")
def recorded(demo_video) -> Path:
    return demo_video("object_transport", 1)  # the default 2 robots


def test_video_decodes_with_markers_in_every_frame(recorded: Path) -> None:
    truth = DemoGroundTruth.load(truth_path_for(recorded))
    params = cv2.aruco.DetectorParameters()
    params.cornerRefinementMethod = cv2.aruco.CORNER_REFINE_CONTOUR
    params.perspectiveRemoveIgnoredMarginPerCell = 0.3
    params.errorCorrectionRate = 1.0
    det = cv2.aruco.ArucoDetector(cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), params)
    to_table = np.linalg.inv(np.array(truth.homography_table_to_pixel))
    cap = cv2.VideoCapture(str(recorded))
    assert cap.isOpened()
    frames = 0
    expected = {0, 1, 46, 47, 48, 49}
    worst_pos, heading_errors = 0.0, []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        assert img.shape == (480, 640, 3)
        corners, ids, _ = det.detectMarkers(img)
        assert ids is not None and expected <= set(ids.ravel().tolist()), f"frame {frames}"
        found = {int(i): c[0] for c, i in zip(corners, ids.ravel(), strict=True)}
        for r in truth.robots:
            q = project(to_table, found[r.id])
            centre = q.mean(axis=0)
            # Forward = corner 3 -> 0 and 2 -> 1, plus the 0 -> 1 and 3 -> 2 edges turned +90 deg.
            f = (q[0] - q[3]) + (q[1] - q[2]) + _left(q[1] - q[0]) + _left(q[2] - q[3])
            err = (math.atan2(f[1], f[0]) - r.theta[frames] + math.pi) % (2 * math.pi) - math.pi
            worst_pos = max(worst_pos, math.hypot(centre[0] - r.x[frames], centre[1] - r.y[frames]))
            heading_errors.append(abs(err))
        frames += 1
    cap.release()
    assert frames == truth.frame_count == len(truth.robots[0].x)
    assert cv2.VideoCapture(str(recorded)).get(cv2.CAP_PROP_FRAME_COUNT) == frames
    # What the vision stage is promised: 5 mm and 2 degrees against the ground truth. OpenCV's
    # contour refinement quantises edges that lie along the pixel grid, so a few frames with
    # axis-aligned robots reach ~2.2 degrees; the 99th percentile is what rendering controls.
    assert worst_pos < 0.005, worst_pos
    assert np.percentile(heading_errors, 99) < math.radians(2)
    assert max(heading_errors) < math.radians(3)


def _left(v: np.ndarray) -> np.ndarray:
    return np.array([-v[1], v[0]])


def test_truth_file_content(recorded: Path) -> None:
    truth = DemoGroundTruth.load(truth_path_for(recorded))
    assert truth.success and truth.task == "object_transport" and truth.fps == 30
    assert np.array(truth.homography_table_to_pixel).shape == (3, 3)
    skills = [s.skill for s in truth.skills if s.robot == 0]
    for name in ("approach", "move_to_contact", "transport", "detach", "retreat"):
        assert name in skills
    assert skills.index("transport") < skills.index("detach") < skills.index("retreat")
    begins = [c for c in truth.contacts if c.kind == "object_robot" and c.event == "begin"]
    assert begins and all(0 <= c.frame < truth.frame_count for c in truth.contacts)
    left = sorted(p.name for p in recorded.parent.iterdir() if not p.name.endswith(".tracks.npz"))
    assert left == [recorded.name, recorded.name + ".truth.json"]  # no temporary file left


def test_cli_list_and_record_count(tmp_path: Path) -> None:
    from lfdc.cli import app

    runner = CliRunner()
    res = runner.invoke(app, ["demo", "list"])
    assert res.exit_code == 0 and res.stdout.split() == list(FAMILIES.names())
    res = runner.invoke(
        app,
        [
            "demo",
            "record",
            "intruder_attack",
            "--count",
            "2",
            "--seed",
            "5",
            "-o",
            str(tmp_path / "d"),
        ],
    )
    assert res.exit_code == 0, res.stdout
    videos = sorted((tmp_path / "d").glob("*.mp4"))
    assert len(videos) == 2 and all(truth_path_for(v).exists() for v in videos)
    assert not list((tmp_path / "d").glob(".*"))  # no temporary files left


def test_cli_record_one(tmp_path: Path) -> None:
    from lfdc.cli import app

    out = tmp_path / "demo.mp4"
    args = ["demo", "record", "object_rotate", "--robots", "2", "--seed", "2", "-o", str(out)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.stdout
    truth = DemoGroundTruth.load(truth_path_for(out))
    assert truth.success and truth.frame_count == cv2.VideoCapture(str(out)).get(
        cv2.CAP_PROP_FRAME_COUNT
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["demo.mp4", "demo.mp4.truth.json"]


def test_cli_sim_view(tmp_path: Path) -> None:
    from lfdc.cli import app

    runner = CliRunner()
    scene = tmp_path / "s.yaml"
    assert (
        runner.invoke(app, ["sim", "generate", "leader_follower", "-o", str(scene)]).exit_code == 0
    )
    res = runner.invoke(
        app, ["sim", "view", str(scene), "-o", str(tmp_path / "v.mp4"), "--seconds", "1"]
    )
    assert res.exit_code == 0, res.stdout
    cap = cv2.VideoCapture(str(tmp_path / "v.mp4"))
    assert cap.get(cv2.CAP_PROP_FRAME_COUNT) == 30


def test_standing_still_is_idle_whatever_the_operator_meant() -> None:
    from lfdc.sim.demonstrators.record import idle_when_still
    from lfdc.sim.groundtruth import SkillInterval

    fps, n = 30.0, 150
    x = np.zeros(n)
    x[:40] = np.arange(40) * 0.05 / fps  # 5 cm/s
    x[40:100] = x[39]  # two seconds still
    x[100:] = x[39] + np.arange(50) * 0.05 / fps
    x[70:73] += 0.0003  # sub-millimetre settling is no motion
    poses = {3: np.column_stack([x, np.zeros(n), np.zeros(n)])}
    skills = [SkillInterval(robot=3, skill="approach", start_frame=0, end_frame=n - 1)]
    out = idle_when_still(skills, poses, fps)
    assert [(s.skill, s.start_frame, s.end_frame) for s in out] == [
        ("approach", 0, 40),
        ("approach", 99, n - 1),
    ]
    # A reversal passes through zero speed for a moment: still a motion.
    t = np.arange(n) / fps
    turn = {3: np.column_stack([0.1 * np.sin(t * 1.5), np.zeros(n), np.zeros(n)])}
    assert idle_when_still(skills, turn, fps) == skills


def test_creeping_against_a_turning_box_is_pushing_it() -> None:
    from lfdc.sim.demonstrators.record import idle_when_still
    from lfdc.sim.groundtruth import SkillInterval

    fps, n = 30.0, 300
    t = np.arange(n) / fps
    # A robot creeping at 3 mm/s, below the still threshold, against a box turning at
    # 3 degrees a second for the middle four seconds.
    robot = {0: np.column_stack([0.003 * t, np.zeros(n), np.zeros(n)])}
    turn = np.clip(t - 3.0, 0.0, 4.0) * math.radians(3.0)
    box = {"box": np.column_stack([np.full(n, 0.2), np.zeros(n), turn])}
    skills = [SkillInterval(robot=0, skill="rotate", start_frame=0, end_frame=n - 1, target="box")]
    touching = {(0, "box"): np.ones(n, dtype=bool)}
    [pushed] = idle_when_still(skills, robot, fps, box, touching)
    assert pushed.skill == "rotate"
    assert abs(pushed.start_frame - 90) <= 5 and abs(pushed.end_frame - 210) <= 5
    # Without touching it, or against a box that does not give, the creep is idle.
    assert idle_when_still(skills, robot, fps, box, {(0, "box"): np.zeros(n, dtype=bool)}) == []
    still_box = {"box": np.column_stack([np.full(n, 0.2), np.zeros(n), np.zeros(n)])}
    assert idle_when_still(skills, robot, fps, still_box, touching) == []


def test_transport_labels_only_a_robot_touching_the_box() -> None:
    """Seed 7000 pushes its box at a slant: the robot beside the box's back corner is as
    far behind as the corner but centimetres from the box, closing in, not pushing."""
    from lfdc.geometry import convex_polygon_gap
    from lfdc.sim.scene import object_outline

    run = run_demo(generate_scene("object_transport", 7000), 7000)
    truth = run.recorder.finish("object_transport", 7000, 30.0, np.eye(3), run.success)
    (box,) = truth.objects
    side = run.scene.robot_defaults.size_m
    pushing = 0
    for s in truth.skills:
        if s.skill != "transport":
            continue
        robot = next(r for r in truth.robots if r.id == s.robot)
        for f in range(s.start_frame, s.end_frame + 1):
            a = np.array(object_outline("box", side, robot.x[f], robot.y[f], robot.theta[f]))
            b = np.array(object_outline(box.shape, box.size_m, box.x[f], box.y[f], box.theta[f]))
            gap = convex_polygon_gap(a, b)
            # Labels change at the 20 Hz control ticks: 4 mm then, a few more by the frame.
            assert gap < 0.007, (s, f, gap)
            pushing += 1
    assert pushing > 100
