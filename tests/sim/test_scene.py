"""Scene files: generation is a pure function of the seed, bad files name file, line and field."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdc.errors import LfdcError, SceneFileError
from lfdc.sim.families import FAMILIES
from lfdc.sim.generate import generate_scene
from lfdc.sim.scene import ObjectSpec, Scene, load_scene, save_scene, semantic_problems

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("task", FAMILIES.names())
def test_generate_is_deterministic_and_valid(task: str) -> None:
    a = generate_scene(task, 7)
    b = generate_scene(task, 7)
    assert a == b
    assert a.task == task and a.seed == 7
    assert semantic_problems(a) == []
    assert generate_scene(task, 8) != a


@pytest.mark.parametrize("task", FAMILIES.names())
@pytest.mark.parametrize("seed", range(6))
def test_generated_scenes_have_no_problems(task: str, seed: int) -> None:
    assert semantic_problems(generate_scene(task, seed)) == []


def test_robot_count_and_unknown_task() -> None:
    assert len(generate_scene("intruder_attack", 1, robots=5).robots) == 5
    with pytest.raises(LfdcError, match="did you mean 'object_rotate'"):
        generate_scene("object_rotat", 1)


def test_round_trip(tmp_path: Path) -> None:
    scene = generate_scene("colour_sorting", 3)
    path = save_scene(scene, tmp_path / "s.yaml")
    assert load_scene(path) == scene


def test_good_file_loads() -> None:
    scene = load_scene(DATA / "good_scene.yaml")
    assert scene.objects[0].shape == "box" and scene.table.width_m == 0.8


@pytest.mark.parametrize(
    ("name", "line", "field", "message"),
    [
        ("bad_outside_table", 9, "objects[0].x", "outside the 0.8 x 0.6 m table"),
        ("bad_overlap", 12, "objects[0].x", "overlaps robot 1"),
        (
            "bad_unknown_colour",
            3,
            "objects[0].colour",
            "unknown colour 'rde' (did you mean 'red'?)",
        ),
        ("bad_negative_size", 4, "objects[0].size_m", "greater than 0"),
        ("bad_unknown_key", 5, "robots[0].heading", "unknown key 'heading'"),
    ],
)
def test_bad_files_report_file_line_field(name: str, line: int, field: str, message: str) -> None:
    path = DATA / f"{name}.yaml"
    with pytest.raises(SceneFileError) as info:
        load_scene(path)
    text = str(info.value)
    assert text.startswith(f"{path}:{line}:")
    assert f" {field}: " in text and message in text


def test_impossible_scene_is_never_written(tmp_path: Path) -> None:
    scene = Scene(objects=[ObjectSpec(id="box", colour="red", size_m=0.08, x=0.79, y=0.3)])
    target = tmp_path / "bad.yaml"
    with pytest.raises(SceneFileError, match="outside"):
        save_scene(scene, target)
    assert list(tmp_path.iterdir()) == []


def test_leader_needs_path() -> None:
    with pytest.raises(ValueError, match="needs a 'path'"):
        ObjectSpec(id="l", kind="leader", colour="red", size_m=0.05, x=0.2, y=0.2)


def test_cli_rejects_bad_scene_and_writes_nothing(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from lfdc.cli import app

    out = tmp_path / "out.mp4"
    res = CliRunner().invoke(app, ["sim", "view", str(DATA / "bad_overlap.yaml"), "-o", str(out)])
    assert res.exit_code != 0
    assert isinstance(res.exception, SceneFileError) and "bad_overlap.yaml:12:" in str(
        res.exception
    )
    assert list(tmp_path.iterdir()) == []


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    task=st.sampled_from(FAMILIES.names()),
    dx=st.floats(-0.05, 0.05),
)
def test_yaml_round_trip_property(
    tmp_path_factory: pytest.TempPathFactory, seed: int, task: str, dx: float
) -> None:
    scene = generate_scene(task, seed)
    moved = scene.model_copy(update={"seed": seed + 1})
    moved.objects[0].x = round(min(max(moved.objects[0].x + dx, 0.1), 0.7), 6)
    path = tmp_path_factory.mktemp("rt") / "s.yaml"
    if semantic_problems(moved):
        with pytest.raises(SceneFileError):
            save_scene(moved, path)
        assert not path.exists()
    else:
        assert load_scene(save_scene(moved, path)) == moved
