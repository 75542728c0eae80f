"""Files other than task and scene files (a demo's ground truth, a baseline model, a
classifier, a calibration), broken as a user may break them: one located line, exit 1."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest

from lfdc.compiler.vision.homography import load_calibration
from lfdc.errors import VisionError
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import scene_to_yaml

ROOT = Path(__file__).resolve().parents[1]
SHIPPED_CLASSIFIER = ROOT / "lfdc" / "skills_lib" / "classifiers" / "segment_skills@7"


def lfdc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "lfdc", *args], capture_output=True, text=True, cwd=ROOT
    )


def one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("error: ")
    return line


@pytest.fixture(scope="module")
def demo(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A recorded demo's truth file and the scene it was recorded on."""
    folder = tmp_path_factory.mktemp("demo")
    video = folder / "demo.mp4"
    proc = lfdc("demo", "record", "intruder_attack", "-o", str(video), "--seed", "1")
    assert proc.returncode == 0, proc.stderr
    scene = folder / "scene.yaml"
    scene.write_text(scene_to_yaml(generate_scene("intruder_attack", 1)))
    return {"truth": folder / "demo.mp4.truth.json", "scene": scene, "folder": folder}


def _truth_break(truth: dict, name: str) -> str:
    if name == "truncated":
        return json.dumps(truth)[:700]
    if name == "short_track":
        robot = truth["robots"][0]
        truth["robots"][0] = robot | {"x": robot["x"][:5]}
    elif name == "nan_fps":
        truth["fps"] = float("nan")
    elif name == "bool_seed":
        truth["seed"] = True
    elif name == "no_robots":
        del truth["robots"]
    return json.dumps(truth)


@pytest.mark.parametrize(
    ("name", "says"),
    [
        ("truncated", "Invalid JSON: EOF while parsing"),
        ("short_track", "track of '0' does not have"),
        ("nan_fps", "fps: Input should be a finite number"),
        ("bool_seed", "seed: Input should be a valid integer"),
        ("no_robots", "robots: Field required"),
    ],
)
def test_sim_view_of_a_corrupt_truth_file_is_one_located_line(
    demo: dict[str, Path], name: str, says: str
) -> None:
    bad = demo["folder"] / f"{name}.truth.json"
    bad.write_text(_truth_break(json.loads(demo["truth"].read_text()), name))
    out = demo["folder"] / f"{name}.mp4"
    line = one_line_error(
        lfdc("sim", "view", str(demo["scene"]), "-o", str(out), "--truth", str(bad))
    )
    assert line.startswith(f"error: {bad}: ") and says in line, line
    assert not out.exists()


def test_sim_view_replays_an_intact_truth_file(demo: dict[str, Path]) -> None:
    out = demo["folder"] / "replay.mp4"
    proc = lfdc("sim", "view", str(demo["scene"]), "-o", str(out), "--truth", str(demo["truth"]))
    assert proc.returncode == 0, proc.stderr
    assert out.stat().st_size > 0


@pytest.mark.parametrize(
    ("manifest", "says"),
    [
        (b"{", "lfdc_baseline.json: not JSON"),
        (b"[1, 2]", "lfdc_baseline.json: not a JSON object"),
        (b'{"format": 1}', "no policy.pth inside"),
    ],
)
def test_baseline_eval_of_a_broken_model_is_one_line(
    tmp_path: Path, manifest: bytes, says: str
) -> None:
    model = tmp_path / "model.zip"
    with zipfile.ZipFile(model, "w") as archive:
        archive.writestr("lfdc_baseline.json", manifest)
        if b"format" not in manifest:
            archive.writestr("policy.pth", b"weights")
    line = one_line_error(lfdc("baseline", "eval", str(model), "--trials", "1"))
    assert line.startswith(f"error: {model}: ") and says in line, line


def test_a_baseline_model_missing_manifest_fields_is_one_line(tmp_path: Path) -> None:
    from lfdc.runtime.baseline.train import MANIFEST_FORMAT, _policy_hash

    model = tmp_path / "model.zip"
    with zipfile.ZipFile(model, "w") as archive:
        archive.writestr("policy.pth", b"weights")
    with zipfile.ZipFile(model) as archive:
        digest = _policy_hash(archive)
    with zipfile.ZipFile(model, "a") as archive:
        archive.writestr(
            "lfdc_baseline.json", json.dumps({"format": MANIFEST_FORMAT, "policy_sha256": digest})
        )
    line = one_line_error(lfdc("baseline", "eval", str(model), "--trials", "1"))
    assert "lfdc_baseline.json: field 'config' missing" in line, line


def test_classifier_show_of_a_manifest_that_is_no_object_is_one_line(tmp_path: Path) -> None:
    folder = tmp_path / "segment_skills@7"
    shutil.copytree(SHIPPED_CLASSIFIER, folder)
    (folder / "manifest.json").write_text("[1, 2, 3]")
    line = one_line_error(lfdc("classifier", "show", str(folder)))
    assert f"{folder / 'manifest.json'}: not a JSON object" in line


def test_a_calibration_file_with_a_billion_laughs_is_refused_quickly(tmp_path: Path) -> None:
    path = tmp_path / "calibration.yaml"
    lines = [f"a0: &a0 [{', '.join(['1.0'] * 9)}]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    path.write_text("\n".join(lines) + "\nhomography: *a9\n")
    start = time.perf_counter()
    with pytest.raises(VisionError, match=r"aliases expand to more than") as info:
        load_calibration(path)
    assert time.perf_counter() - start < 1.0
    assert "\n" not in str(info.value)


def test_a_calibration_that_is_no_regular_file_is_refused(tmp_path: Path) -> None:
    with pytest.raises(VisionError, match="is a folder, not a file"):
        load_calibration(tmp_path)
    good = tmp_path / "calibration.json"
    good.write_text(json.dumps({"homography": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}))
    assert load_calibration(good).shape == (3, 3)
