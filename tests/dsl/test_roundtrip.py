"""Task files survive load -> save -> load unchanged, and edits keep the user's comments."""

from __future__ import annotations

from pathlib import Path

import pytest

from lfdc.dsl.taskfile import SCHEMA_COMMENT_PREFIX, load_task, save_task
from lfdc.errors import TaskFileError

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.yaml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_validate_clean(path: Path) -> None:
    doc = load_task(path)
    assert doc.problems() == []
    assert path.read_text().startswith("# " + SCHEMA_COMMENT_PREFIX)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_save_then_load_is_equal_and_deterministic(path: Path, tmp_path: Path) -> None:
    task = load_task(path).task
    first = save_task(task, tmp_path / "a.yaml")
    second = save_task(load_task(first).task, tmp_path / "b.yaml")
    assert load_task(second).task == task
    assert first.read_text() == second.read_text()
    assert first.read_text().startswith("# " + SCHEMA_COMMENT_PREFIX)


def _by_name(name: str) -> Path:
    return next(p for p in EXAMPLES if p.stem == name)


def test_edit_keeps_comments_and_key_order(tmp_path: Path) -> None:
    src = _by_name("intruder_attack").read_text()
    path = tmp_path / "task.yaml"
    path.write_text(src)
    doc = load_task(path)
    doc.set(("segments", 0, "timeout_s"), 45.0)
    doc.save()
    text = path.read_text()
    assert load_task(path).task.segments[0].timeout_s == 45.0
    changed = [(a, b) for a, b in zip(src.splitlines(), text.splitlines(), strict=True) if a != b]
    assert changed == [("    timeout_s: 30.0", "    timeout_s: 45.0")]


def test_added_key_keeps_every_comment(tmp_path: Path) -> None:
    src = _by_name("colour_sorting").read_text()
    path = tmp_path / "task.yaml"
    path.write_text(src)
    doc = load_task(path)
    doc.set(("segments", 2, "timeout_s"), 90.0)
    doc.save()
    text = path.read_text()
    comments = [line.strip() for line in src.splitlines() if line.strip().startswith("#")]
    assert [line.strip() for line in text.splitlines() if line.strip().startswith("#")] == comments
    assert load_task(path).task.segments[2].timeout_s == 90.0
    assert len(text.splitlines()) == len(src.splitlines()) + 1


def test_invalid_edit_is_refused_and_rolled_back(tmp_path: Path) -> None:
    path = tmp_path / "task.yaml"
    path.write_text(EXAMPLES[0].read_text())
    doc = load_task(path)
    before = doc.text()
    with pytest.raises(TaskFileError, match="greater than 0"):
        doc.set(("segments", 0, "timeout_s"), -1.0)
    assert doc.text() == before


def test_segment_comments_are_written(tmp_path: Path) -> None:
    task = load_task(EXAMPLES[0]).task
    seg = task.segments[0].id
    out = save_task(task, tmp_path / "t.yaml", segment_comments={seg: "drive to the ring"})
    assert "# drive to the ring" in out.read_text()
    assert load_task(out).task == task


def test_a_goal_the_runtime_cannot_execute_is_a_located_problem(monkeypatch, tmp_path) -> None:
    import lfdc.runtime.capabilities as capabilities

    monkeypatch.setattr(
        capabilities, "EXECUTABLE_GOAL_TYPES", capabilities.EXECUTABLE_GOAL_TYPES - {"contact"}
    )
    path = EXAMPLES[-1]  # object_transport.yaml
    problems = load_task(path).problems()
    assert [p.field for p in problems] == ["segments[0].goal", "segments[1].goal"]
    assert all("the runtime cannot execute 'contact' goals yet" in p.message for p in problems)
    assert problems[0].line == 53
