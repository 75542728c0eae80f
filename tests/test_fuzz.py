"""The fuzz suite's fast slice: bad task files, scenes, videos, numbers and outputs through
every command that reads them, each judged by :func:`tests.fuzz.judge.run_case` (no
traceback, the right exit, inputs untouched, nothing left behind, within 5 s).

``bench/bench_fuzz.py`` runs the same makers over thousands of cases. Skill folders: a real
learned skill damaged every way (:mod:`tests.fuzz.skill_cases`) through ``lfdc skills``
and ``run``/``eval``/``compile --skills``, and hostile archives through ``skills import``.
"""

from __future__ import annotations

import random
import shutil
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfdc.cli.options import fold_seed
from tests.fuzz import other_cases, skill_cases, task_cases
from tests.fuzz.judge import Case, run_case

FEW = settings(
    max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
SOME = settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
RANDOMS = st.randoms(use_true_random=False)


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A task, a scene and a real video to corrupt or to name as inputs."""
    folder = tmp_path_factory.mktemp("fuzz")
    task = folder / "task.yaml"
    task.write_text(task_cases.BASE_TASK)
    scene = folder / "scene.yaml"
    scene.write_text(other_cases.base_scene_text())
    return {"folder": folder, "task": task, "scene": scene,
            "video": other_cases.make_base_video(folder)}  # fmt: skip


def _check(cases: list[Case]) -> None:
    bad = [o for o in (run_case(c) for c in cases) if not o.ok]
    assert not bad, "\n\n".join(o.describe() for o in bad)


def _fresh(world: dict[str, Path], name: str) -> Path:
    folder = world["folder"] / name
    shutil.rmtree(folder, ignore_errors=True)
    folder.mkdir()
    return folder


def test_the_base_files_are_valid(world: dict[str, Path]) -> None:
    from lfdc.dsl.taskfile import validate_task_file
    from lfdc.sim.scene import load_scene

    assert validate_task_file(world["task"]) == []
    load_scene(world["scene"])


@pytest.mark.parametrize("name", sorted(task_cases.SANITY_BREAKS))
@FEW
@given(rng=RANDOMS)
def test_physically_absurd_task_is_refused_by_every_command(
    name: str, rng: random.Random, world: dict[str, Path]
) -> None:
    _check(task_cases.sanity_case(rng, _fresh(world, "sanity"), name))


@pytest.mark.parametrize("name", sorted(task_cases.YAML_BOMBS))
@FEW
@given(rng=RANDOMS)
def test_yaml_bomb_is_refused_before_it_expands(
    name: str, rng: random.Random, world: dict[str, Path]
) -> None:
    # Refused by every command within the case bound (a bomb expanded takes minutes and
    # gigabytes); how fast is bench_fuzz's to say (slowest case), not a timed unit test.
    _check(task_cases.bomb_case(rng, _fresh(world, "bomb"), name))


def test_inputs_that_are_no_file_are_refused(world: dict[str, Path]) -> None:
    _check(task_cases.special_input_cases(_fresh(world, "special")))


@SOME
@given(rng=RANDOMS)
def test_randomly_mutated_task_never_breaks_a_command(
    rng: random.Random, world: dict[str, Path]
) -> None:
    folder = _fresh(world, "mutant")
    path, cases = task_cases.mutant_cases(rng, folder)
    outcomes = [run_case(c) for c in cases]
    assert all(o.ok for o in outcomes), "\n\n".join(o.describe() for o in outcomes if not o.ok)
    if outcomes[0].exit_code == 1:
        _check(task_cases.follow_up(path, folder))


@pytest.mark.parametrize("name", other_cases.SCENE_BREAKS)
@FEW
@given(rng=RANDOMS)
def test_impossible_scene_is_refused(name: str, rng: random.Random, world: dict[str, Path]) -> None:
    base = world["scene"].read_text()
    _check(other_cases.scene_case(rng, _fresh(world, "scene"), base, name))


@settings(max_examples=10, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(rng=RANDOMS)
def test_randomly_mutated_scene_never_breaks_sim_view(
    rng: random.Random, world: dict[str, Path]
) -> None:
    base = world["scene"].read_text()
    _check(other_cases.scene_mutant(rng, _fresh(world, "scene_mutant"), base))


@pytest.mark.parametrize("name", other_cases.VIDEO_BREAKS)
@settings(max_examples=2, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(rng=RANDOMS)
def test_broken_video_is_refused_by_compile(
    name: str, rng: random.Random, world: dict[str, Path]
) -> None:
    _check(other_cases.video_case(rng, _fresh(world, "video"), world["video"], name))


@pytest.mark.parametrize("name", other_cases.PROFILE_BREAKS)
@settings(max_examples=2, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(rng=RANDOMS)
def test_broken_camera_profile_is_refused_by_compile(
    name: str, rng: random.Random, world: dict[str, Path]
) -> None:
    _check(other_cases.profile_case(rng, _fresh(world, "profile"), world["video"], name))


def test_out_of_range_numbers_are_usage_errors_naming_the_option(world: dict[str, Path]) -> None:
    _check(other_cases.usage_cases(_fresh(world, "usage"), world["task"], world["scene"]))


def test_outputs_that_are_inputs_folders_or_below_a_file_are_refused(
    world: dict[str, Path],
) -> None:
    folder = _fresh(world, "outputs")
    _check(other_cases.output_cases(folder, world["task"], world["scene"], world["video"]))


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(seed=st.integers())
def test_any_integer_is_a_seed_and_folds_the_same_way(seed: int, world: dict[str, Path]) -> None:
    from lfdc.sim.scene import load_scene

    out = _fresh(world, "seed") / "scene.yaml"
    case = Case("option:seed", ["sim", "generate", "intruder_attack", "-o", str(out),
                                f"--seed={seed}"], "ok")  # fmt: skip
    _check([case])
    assert load_scene(out).seed == fold_seed(seed)


@pytest.fixture(scope="module")
def skill_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A store holding a real learned skill (``transport@1``), never changed by a case."""
    return skill_cases.make_base_store(tmp_path_factory.mktemp("skills"))


@pytest.mark.parametrize("name", sorted(skill_cases.FOLDER_BREAKS))
@settings(max_examples=2, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(rng=RANDOMS)
def test_a_damaged_skill_folder_is_refused_by_every_command_reading_the_store(
    name: str, rng: random.Random, world: dict[str, Path], skill_store: Path
) -> None:
    folder = _fresh(world, "skill")
    _check(skill_cases.folder_case(rng, folder, skill_store, world["video"], name))


@pytest.mark.parametrize("name", skill_cases.ARCHIVE_BREAKS)
@settings(max_examples=2, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
@given(rng=RANDOMS)
def test_a_hostile_skill_archive_is_refused_and_the_store_kept(
    name: str, rng: random.Random, world: dict[str, Path], skill_store: Path
) -> None:
    _check(skill_cases.archive_case(rng, _fresh(world, "archive"), skill_store, name))


def test_the_base_skill_store_is_sound(world: dict[str, Path], skill_store: Path) -> None:
    """The cases above are refused for their damage: the undamaged store is accepted."""
    from lfdc.skills_lib.store import SkillStore

    SkillStore(skill_store).check()
    folder = _fresh(world, "intact")
    s, tar, other = str(skill_store), folder / "t.tar.gz", folder / "other"
    _check([
        Case("skill:intact", ["skills", "list", "--skills", s], "ok", [skill_store]),
        Case("skill:intact", ["skills", "show", "transport@1", "--skills", s], "ok", [skill_store]),
        Case("skill:intact", ["skills", "export", "transport", "-o", str(tar), "--skills", s],
             "ok", [skill_store]),
        Case("skill:intact", ["skills", "import", str(tar), "--skills", str(other)], "ok",
             [skill_store, tar]),
    ])  # fmt: skip
    assert SkillStore(other).get("transport@1").manifest.files == (
        SkillStore(skill_store).get("transport@1").manifest.files
    )


def test_an_export_into_the_store_it_reads_is_refused(
    world: dict[str, Path], skill_store: Path
) -> None:
    s = str(skill_store)
    inside = [skill_store / "transport@1" / "policy.pth", skill_store / "x.tar.gz",
              skill_store / "transport@1" / "new" / "x.tar.gz"]  # fmt: skip
    _check([
        Case("output:inside_store", ["skills", "export", "transport", "-o", str(out), "--skills", s],
             "refused", [skill_store], [out])
        for out in inside
    ])  # fmt: skip
