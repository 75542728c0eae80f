"""Every case issue 22 found, as a user hits it: the exact exit code, one line, no traceback,
the input intact and nothing left behind."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from lfdc.cli.options import fold_seed
from lfdc.dsl.taskfile import validate_task_file
from lfdc.errors import OutputError
from lfdc.files import atomic_write_text
from tests.fuzz.task_cases import BASE_TASK

ROOT = Path(__file__).resolve().parents[1]


def lfdc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "lfdc", *args], capture_output=True, text=True, cwd=ROOT
    )


def _task(tmp_path: Path, edit: dict | None = None, text: str | None = None) -> Path:
    path = tmp_path / "task.yaml"
    if text is None:
        data = yaml.safe_load(BASE_TASK)
        for key, value in (edit or {}).items():
            node = data
            *parents, last = key.split(".")
            for part in parents:
                node = node[int(part)] if part.isdigit() else node[part]
            node[int(last) if last.isdigit() else last] = value
        text = yaml.safe_dump(data, sort_keys=False)
    path.write_text(text)
    return path


def _laughs() -> str:
    lines = [f"a0: &a0 [{', '.join(['lol'] * 9)}]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    return "\n".join(lines) + "\n"


def test_a_billion_laughs_file_is_refused_at_its_line_in_well_under_a_second(
    tmp_path: Path,
) -> None:
    path = _task(tmp_path, text=_laughs())
    start = time.perf_counter()
    (problem,) = validate_task_file(path)
    assert time.perf_counter() - start < 0.5
    assert str(problem).startswith(f"{path}:6:10: aliases expand to more than 100,000 nodes")
    proc = lfdc("validate", str(path))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr


@pytest.mark.parametrize(
    ("scalar", "message"),
    [
        ("9" * 5000, "Exceeds the limit (4300 digits)"),
        ("!!python/object:os.system x", "could not determine a constructor"),
        ("!!timestamp not-a-date", "cannot read 'not-a-date' as timestamp"),
        ("!!int abc", "invalid literal for int()"),
    ],
    ids=["5000-digits", "python-tag", "bad-timestamp", "bad-int"],
)
def test_a_scalar_yaml_cannot_build_is_a_located_error(
    scalar: str, message: str, tmp_path: Path
) -> None:
    path = _task(tmp_path, text=BASE_TASK.replace("timeout_s: 30.0", f"timeout_s: {scalar}"))
    (problem,) = validate_task_file(path)
    assert str(problem).startswith(f"{path}:43:16: YAML value: ") and message in str(problem)


@pytest.mark.parametrize(
    "argv",
    [
        ["eval", "{t}", "--trials", "1", "--json", "{t}"],
        ["inspect", "{t}", "--graph", "{t}"],
        ["run", "{t}", "--quiet", "--record", "{t}"],
    ],
    ids=["eval-json", "inspect-graph", "run-record"],
)
def test_an_output_that_is_the_input_is_refused_and_the_input_kept(
    argv: list[str], tmp_path: Path
) -> None:
    path = _task(tmp_path)
    before = path.read_bytes()
    proc = lfdc(*[a.format(t=path) for a in argv])
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert proc.stderr.strip() == (
        f"error: {path}: is an input of this command ({path}); refusing to overwrite it"
    )
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["task.yaml"]


@pytest.mark.parametrize(
    "argv",
    [
        ["eval", "{t}", "--trials", "1", "--json", "{f}/results.json"],
        ["schema", "-o", "{f}/schema.json"],
        ["demo", "record", "intruder_attack", "-o", "{f}/demo.mp4"],
        ["run", "{t}", "--quiet", "--record", "{f}/run.mp4"],
    ],
    ids=["eval-json", "schema", "demo-record", "run-record"],
)
def test_an_output_that_cannot_be_written_is_one_line_naming_it(
    argv: list[str], tmp_path: Path
) -> None:
    path = _task(tmp_path)
    blocker = tmp_path / "a_file"  # a file where a folder would have to be
    blocker.write_text("x")
    proc = lfdc(*[a.format(t=path, f=blocker) for a in argv])
    assert proc.returncode == 1, proc.stdout + proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"error: {blocker}/") and "cannot write" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "task.yaml"]


def test_the_atomic_writer_names_the_path_and_leaves_nothing(tmp_path: Path) -> None:
    target = tmp_path / "taken"
    target.mkdir()
    with pytest.raises(OutputError, match=f"{target}: cannot write"):
        atomic_write_text(target, "text")
    assert list(tmp_path.iterdir()) == [target] and list(target.iterdir()) == []


@pytest.mark.parametrize("seed", [-1, -(2**70)])
def test_run_takes_a_negative_seed_as_eval_does(seed: int, tmp_path: Path) -> None:
    path = _task(tmp_path)
    proc = lfdc("run", str(path), f"--seed={seed}", "--quiet")
    assert proc.returncode in (0, 1) and "Traceback" not in proc.stderr, proc.stderr
    assert f"scene seed {fold_seed(seed)}" in proc.stdout


def test_seeds_fold_the_same_way_and_keep_non_negative_ones() -> None:
    assert [fold_seed(s) for s in (0, 7, 2**64 + 3)] == [0, 7, 2**64 + 3]
    assert fold_seed(-1) == 2**64 - 1 and fold_seed(-(2**70)) == (-(2**70)) % 2**64
    assert fold_seed(-1, 2**32) == 2**32 - 1 and fold_seed(2**32, 2**32) == 0


def test_a_generated_scene_is_the_same_for_the_same_non_negative_seed(tmp_path: Path) -> None:
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.scene import load_scene

    out = tmp_path / "scene.yaml"
    proc = lfdc("sim", "generate", "object_transport", "-o", str(out), "--seed", "61001")
    assert proc.returncode == 0, proc.stderr
    assert load_scene(out) == generate_scene("object_transport", 61001)


@pytest.mark.parametrize("value", ["inf", "1e308", "nan", "-1"])
def test_sim_view_seconds_must_be_finite_and_bounded(value: str, tmp_path: Path) -> None:
    scene = tmp_path / "scene.yaml"
    assert lfdc("sim", "generate", "intruder_attack", "-o", str(scene)).returncode == 0
    proc = lfdc("sim", "view", str(scene), "-o", str(tmp_path / "v.mp4"), "--seconds", value)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "Invalid value for '--seconds'" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.yaml"]


def test_eval_refuses_a_ring_of_infinite_radius(tmp_path: Path) -> None:
    path = _task(tmp_path, {"segments.0.goal.radius_m": float("inf")})
    proc = lfdc("eval", str(path), "--trials", "1", "--workers", "1")
    assert proc.returncode == 1
    assert "segments[0].goal.radius_m: Input should be a finite number" in proc.stderr


ABSURD = {
    "ring_100m": ({"segments.0.goal.radius_m": 100.0}, "segments[0].goal.radius_m",
                  "100 m: a ring this wide does not fit on the 0.8 x 0.6 m table (at most 0.5 m)"),
    "ring_1e308": ({"segments.0.goal.radius_m": 1e308}, "segments[0].goal.radius_m",
                   "1e+308 m: a ring this wide does not fit"),
    "ring_inf": ({"segments.0.goal.radius_m": float("inf")}, "segments[0].goal.radius_m",
                 "Input should be a finite number"),
    "robots_1e9": ({"entities.roles.0.robots": {"min": 10**9}}, "entities.roles[0].robots.min",
                   "1000000000 robots: the simulator holds at most 10"),
    "demo_robots_000": ({"entities.roles.0.demo_robots": [0, 0, 0]},
                        "entities.roles[0].demo_robots[1]", "demo robot 0 is listed twice"),
    "demo_robot_minus_1": ({"entities.roles.0.demo_robots": [-1]},
                           "entities.roles[0].demo_robots[0]",
                           "Input should be greater than or equal to 0"),
    "homography_zero": ({"source.homography": [[0.0] * 3] * 3}, "source.homography",
                        "not invertible or badly conditioned"),
    "homography_nan": ({"source.homography.1.1": float("nan")}, "source.homography[1][1]",
                       "Input should be a finite number"),
    "image_size_0": ({"source.image_size": [0, 0]}, "source.image_size",
                     "image size 0 x 0 px is empty"),
    "feature_nan": ({"keypoints.1.features.0.object_rel_m": [float("nan"), 0.0]},
                    "keypoints[1].features[0].object_rel_m[0]", "Input should be a finite number"),
    "feature_not_a_demo_robot": ({"keypoints.1.features.0.robot": 7},
                                 "keypoints[1].features[0].robot",
                                 "robot 7 is no demo robot of any role (demo robots: 0, 1, 2)"),
    "segment_start_is_end": ({"segments.0.start": "k_start", "segments.0.end": "k_start"},
                             "segments[0].end", "starts and ends at keypoint 'k_start' at frame 0"),
    "timeout_true": ({"segments.0.timeout_s": True}, "segments[0].timeout_s",
                     "Input should be a number, not true"),
    "family_contradicts_goals": ({"family": "leader_follower"}, "family",
                                 "a leader_follower task is judged on a formation_line"),
}  # fmt: skip


@pytest.mark.parametrize("name", list(ABSURD))
def test_validate_refuses_what_no_table_top_can_mean(name: str, tmp_path: Path) -> None:
    edit, field, message = ABSURD[name]
    path = _task(tmp_path, edit)
    problems = [str(p) for p in validate_task_file(path)]
    hits = [p for p in problems if f": {field}: " in p and message in p]
    assert hits, problems
    assert all(p.startswith(f"{path}:") and p.count(":") >= 4 for p in problems)


def test_validate_prints_one_located_line_and_exits_1_for_an_absurd_file(tmp_path: Path) -> None:
    path = _task(tmp_path, {"segments.0.goal.radius_m": 100.0})
    proc = lfdc("validate", str(path))
    assert proc.returncode == 1 and "Traceback" not in proc.stderr
    (line,) = proc.stdout.splitlines()
    assert line.startswith(f"{path}:") and "segments[0].goal.radius_m: 100 m:" in line
