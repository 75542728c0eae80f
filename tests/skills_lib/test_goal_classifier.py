"""The goal classifier C(I): its view, its dataset from compiled demos, training, files."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

from lfdc.dsl.vocab import PALETTE_BGR
from lfdc.sim.camera import OverheadCamera
from lfdc.sim.generate import generate_scene
from lfdc.sim.world import World
from lfdc.skills_lib.learned.goal_view import GoalView, table_to_pixel_from_tracks

torch = pytest.importorskip("torch")

from lfdc.skills_lib.learned.goal_classifier import (  # noqa: E402
    MANIFEST_FILE,
    WEIGHTS_FILE,
    GoalClassifier,
    GoalClassifierError,
    build_network,
)
from lfdc.skills_lib.learned.goal_training import (  # noqa: E402
    TrainSettings,
    choose_threshold,
    confusion,
    fit,
    torch_threads,
)


def scene_state(task: str, seed: int, box_pose: tuple[float, float, float]) -> tuple:
    """A generated scene's camera and world state with its box moved to ``box_pose``."""
    scene = generate_scene(task, seed)
    state = World(scene).state()
    poses = state.object_poses.copy()
    poses[0] = box_pose
    return (
        scene,
        OverheadCamera(scene.camera, scene.table),
        dataclasses.replace(state, object_poses=poses),
    )


def colour_mask(crop: np.ndarray, bgr: tuple[int, int, int], tol: int = 45) -> np.ndarray:
    return np.all(np.abs(crop.astype(int) - np.array(bgr)) < tol, axis=2)


# --- the view ---------------------------------------------------------------------------


@pytest.mark.parametrize("heading_rad", [0.0, 0.5, -2.0])
def test_a_view_on_a_rendered_box_has_it_centred_and_square_to_the_crop(heading_rad: float) -> None:
    scene, cam, state = scene_state("object_rotate", 3, (0.41, 0.27, heading_rad))
    box = scene.objects[0]
    view = GoalView((0.41, 0.27), heading_rad, half_extent_m=0.1, size_px=64)
    crop = view.crop(cam.render(state), cam.homography_table_to_pixel)
    assert crop.shape == (64, 64, 3) and crop.dtype == np.uint8
    mask = colour_mask(crop, PALETTE_BGR[box.colour]) | colour_mask(crop, (255, 255, 255), 60)
    ys, xs = np.nonzero(mask)
    assert abs(xs.mean() - 31.5) < 0.8 and abs(ys.mean() - 31.5) < 0.8
    # turned with the box, the box is an axis-aligned square of its size in the crop
    side_px = box.size_m / (2 * 0.1) * 64
    assert abs((xs.max() - xs.min() + 1) - side_px) < 2.5
    assert abs((ys.max() - ys.min() + 1) - side_px) < 2.5
    # and its white dot (towards +heading) lies right of the centre
    dot_y, dot_x = np.nonzero(colour_mask(crop, (255, 255, 255), 40) & mask)
    assert dot_x.mean() > 31.5 + 0.15 * side_px and abs(dot_y.mean() - 31.5) < 2.0


def test_a_view_off_the_box_does_not_centre_it() -> None:
    scene, cam, state = scene_state("object_rotate", 3, (0.41, 0.27, 0.0))
    view = GoalView((0.45, 0.27), 0.0, half_extent_m=0.1, size_px=64)
    crop = view.crop(cam.render(state), cam.homography_table_to_pixel)
    _, xs = np.nonzero(colour_mask(crop, PALETTE_BGR[scene.objects[0].colour]))
    assert xs.mean() < 31.5 - 0.04 / 0.2 * 64 + 2  # 4 cm left of the centre


def test_the_compiler_homography_is_inverted_into_table_to_pixel() -> None:
    scene = generate_scene("object_transport", 1)
    h = OverheadCamera(scene.camera, scene.table).homography_table_to_pixel
    pixel_to_table = np.linalg.inv(h) * 3.0  # any scale: homographies are projective
    assert np.allclose(table_to_pixel_from_tracks(pixel_to_table), h / h[2, 2])


def test_a_view_rejects_an_empty_size() -> None:
    with pytest.raises(ValueError, match="half_extent_m"):
        GoalView((0.0, 0.0), 0.0, 0.0, 64)


# --- learning ---------------------------------------------------------------------------


def rendered_transport_set(seeds: range, per_scene: int, size_px: int = 32) -> tuple:
    """Crops of the zone with the box inside it (1) or 7-15 cm away (0), camera effects on."""
    crops, labels = [], []
    for seed in seeds:
        scene, cam, state = scene_state("object_transport", seed, (0.0, 0.0, 0.0))
        zone = scene.zones[0]
        view = GoalView((zone.x, zone.y), 0.0, 0.16, size_px)
        rng = np.random.default_rng(seed)
        for k in range(per_scene):
            inside = k % 2 == 0
            r = rng.uniform(0.0, 0.03) if inside else rng.uniform(0.07, 0.15)
            a = rng.uniform(-math.pi, math.pi)
            pose = (zone.x + r * math.cos(a), zone.y + r * math.sin(a), rng.uniform(-1, 1))
            moved = dataclasses.replace(state, object_poses=np.array([pose]))
            crops.append(view.crop(cam.render(moved), cam.homography_table_to_pixel))
            labels.append(int(inside))
    return np.array(crops), np.array(labels)


def test_the_cnn_learns_rendered_goal_frames_of_unseen_scenes_well_above_chance() -> None:
    train_x, train_y = rendered_transport_set(range(10, 16), 24)
    val_x, val_y = rendered_transport_set(range(40, 43), 24)
    torch.manual_seed(0)
    net = build_network(32)
    settings = TrainSettings(size_px=32, steps=150, batch_size=32)
    with torch_threads(1):
        fit(net, _dataset(train_x, train_y), settings, seed=0)
    clf = GoalClassifier(net, 0.16, 32, 0.5, "zone")
    m = confusion(clf.probability(val_x), val_y, 0.5)
    assert m["accuracy"] >= 0.85, m


def _dataset(x: np.ndarray, y: np.ndarray):
    from lfdc.skills_lib.learned.goal_data import GoalDataset

    n = len(y)
    return GoalDataset(
        x, y.astype(np.int64), np.zeros(n, np.int64), np.ones(n, np.int64), ("r",) * n
    )


def test_the_threshold_keeps_false_positives_within_the_limit() -> None:
    probs = np.array([0.1, 0.2, 0.55, 0.7, 0.9, 0.6, 0.95, 0.99])
    labels = np.array([0, 0, 0, 0, 0, 1, 1, 1])
    t = choose_threshold(probs, labels, 0.2)  # one of the five negatives may pass
    assert 0.7 < t <= 0.9
    assert confusion(probs, labels, t)["false_positive_rate"] <= 0.2
    assert choose_threshold(np.array([0.1, 0.9]), np.array([0, 1]), 0.01) == 0.5


# --- files ------------------------------------------------------------------------------


@pytest.fixture
def saved(tmp_path: Path) -> tuple[GoalClassifier, Path]:
    torch.manual_seed(3)
    clf = GoalClassifier(build_network(32), 0.08, 32, 0.7, "object_start", "t", "s_rotate")
    clf.metrics = {"validation": {"all": {"accuracy": 0.5}}}
    hashes = clf.save(tmp_path)
    assert set(hashes) == {WEIGHTS_FILE, MANIFEST_FILE}
    return clf, tmp_path


def test_a_saved_classifier_loads_with_identical_probabilities(saved) -> None:
    clf, folder = saved
    crops = np.random.default_rng(0).integers(0, 256, (5, 32, 32, 3), dtype=np.uint8)
    back = GoalClassifier.load(folder)
    assert np.array_equal(back.probability(crops), clf.probability(crops))
    assert (back.threshold, back.reference, back.half_extent_m) == (0.7, "object_start", 0.08)
    assert back.metrics == clf.metrics


def test_a_truncated_weights_file_is_refused_naming_it(saved) -> None:
    _, folder = saved
    blob = (folder / WEIGHTS_FILE).read_bytes()
    (folder / WEIGHTS_FILE).write_bytes(blob[: len(blob) // 2])
    with pytest.raises(GoalClassifierError, match=r"classifier\.pt.*sha256"):
        GoalClassifier.load(folder)


def test_an_edited_manifest_is_refused_naming_it(saved) -> None:
    _, folder = saved
    path = folder / MANIFEST_FILE
    data = json.loads(path.read_text())
    data["threshold"] = 0.1
    path.write_text(json.dumps(data))
    with pytest.raises(GoalClassifierError, match=r"classifier\.json.*edited"):
        GoalClassifier.load(folder)
    path.write_text(path.read_text()[:40])
    with pytest.raises(GoalClassifierError, match=r"classifier\.json.*JSON"):
        GoalClassifier.load(folder)


def test_a_rendered_frame_is_scored_through_its_view(saved) -> None:
    clf, _ = saved
    _, cam, state = scene_state("object_rotate", 3, (0.41, 0.27, 0.2))
    view = clf.view((0.41, 0.27), 0.2)
    p = clf.goal_probability(cam.render(state), cam.homography_table_to_pixel, view)
    assert 0.0 <= p <= 1.0
    assert p == pytest.approx(
        float(
            clf.probability(view.crop(cam.render(state), cam.homography_table_to_pixel)[None])[0]
        ),
        abs=0.02,
    )


# --- a recorded, compiled demo ----------------------------------------------------------


@pytest.fixture(scope="module")
def rotate_demo(demo_video):
    """One recorded object-rotate demo, compiled from its pixels."""
    from lfdc.compiler.compile import compile_video
    from lfdc.skills_lib.learned.goal_demo import goal_demo_from_compile, learned_segment

    video = demo_video("object_rotate", 704)
    result = compile_video(video)
    seg = learned_segment(result.task)
    return goal_demo_from_compile(video, result.task, result.tracks, seg)


def test_a_compiled_rotate_demo_labels_frames_after_its_end_keypoint_as_goal(rotate_demo) -> None:
    from lfdc.skills_lib.learned.goal_data import SampleCounts, demo_view, read_crops, real_frames
    from lfdc.skills_lib.learned.goal_demo import check_demo_goal

    demo = rotate_demo
    assert check_demo_goal(demo) is None
    start = demo.object_pose(demo.start_frame)
    assert demo.view_centre_xy == (start[0], start[1]) and demo.view_heading_rad == start[2]
    assert demo.goal_theta == pytest.approx(start[2] + math.pi, abs=1e-3)
    picked = real_frames(demo, SampleCounts(), np.random.default_rng(0))
    assert {k for _, k in picked.values()} == {"goal", "near", "early"}
    for frame, (label, _) in picked.items():
        assert (frame > demo.end_frame) == (label == 1)
    # in the view, the box's white dot starts on the right and ends on the left
    view = demo_view(demo, 0.08, 64)
    first, last = read_crops(demo, [0, demo.frame_count - 1], view)
    for crop, right in ((first, True), (last, False)):
        _, xs = np.nonzero(colour_mask(crop, (255, 255, 255), 50)[16:48, 16:48])
        assert (xs.mean() + 16 > 31.5) == right


@pytest.mark.slow
def test_a_classifier_trained_on_recorded_demos_scores_its_validation_demo(tmp_path: Path) -> None:
    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_demo
    from lfdc.skills_lib.learned.goal_training import train_goal_classifier

    videos = [
        record_demo("object_rotate", s, None, tmp_path / f"r{s}.mp4") for s in (701, 703, 704, 705)
    ]
    task = compile_video(videos[0]).task
    # the family's goal: a demo compiled alone may snap its half turn to 165 degrees
    segs = [
        s.model_copy(update={"goal": s.goal.model_copy(update={"rotation_rad": round(math.pi, 5)})})
        if s.id == "s_rotate"
        else s
        for s in task.segments
    ]
    task = task.model_copy(update={"segments": segs})
    clf = train_goal_classifier(tmp_path, task, seed=0, settings=TrainSettings(steps=400))
    val = clf.metrics["validation"]["real"]
    assert val["accuracy"] >= 0.8 and val["false_positive_rate"] <= 0.1, clf.metrics
    clf.save(tmp_path / "c")
    assert GoalClassifier.load(tmp_path / "c").threshold == clf.threshold


def test_importing_the_goal_classifier_does_not_import_torch() -> None:
    import subprocess
    import sys

    code = (
        "import sys, lfdc.skills_lib.learned.goal_training, lfdc.skills_lib.learned.goal_classifier;"
        "print('torch' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
