"""Generated task graphs validate clean; each generated corruption gets its own message and line.

Expected lines are found by scanning the written text, independently of the code under test.
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.taskfile import save_task, validate_task_file
from lfdc.dsl.yamlio import Diagnostic
from tests.dsl.strategies import task_graphs

SETTINGS = settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _write(task: TaskGraph, tmp_path: Path) -> tuple[Path, list[str]]:
    path = save_task(task, tmp_path / "task.yaml")
    return path, path.read_text().splitlines()


def _segment_line(lines: list[str], seg_id: str, key: str) -> int:
    """1-based line of ``key:`` inside segment ``seg_id``'s block."""
    start = lines.index(f"  - id: {seg_id}")
    for i in range(start + 1, len(lines)):
        if lines[i].startswith(f"    {key}:"):
            return i + 1
        if lines[i].startswith("  - ") or not lines[i].startswith(" "):
            break
    raise AssertionError(f"{key} not found in {seg_id}")


def _problems(path: Path) -> list[Diagnostic | str]:
    return validate_task_file(path)


@SETTINGS
@given(task=task_graphs())
def test_valid_graphs_validate_clean(task: TaskGraph, tmp_path: Path) -> None:
    path, _ = _write(task, tmp_path)
    assert _problems(path) == []


@SETTINGS
@given(task=task_graphs(), data=st.data())
def test_dangling_keypoint(task: TaskGraph, data: st.DataObject, tmp_path: Path) -> None:
    path, lines = _write(task, tmp_path)
    k = data.draw(st.integers(0, len(task.segments) - 1))
    line = _segment_line(lines, f"s{k}", "start")
    lines[line - 1] = "    start: k_missing"
    path.write_text("\n".join(lines) + "\n")
    (problem,) = _problems(path)
    assert isinstance(problem, Diagnostic)
    assert (problem.line, problem.col, problem.field) == (line, 5, f"segments[{k}].start")
    assert problem.message.startswith("unknown keypoint 'k_missing'")


@SETTINGS
@given(task=task_graphs())
def test_cycle(task: TaskGraph, tmp_path: Path) -> None:
    n = len(task.segments)
    edges = [*task.edges, {"source": f"s{n - 1}", "target": "s0"}]
    bad = TaskGraph.model_validate({**task.model_dump(), "edges": edges})
    path, lines = _write(bad, tmp_path)
    problems = _problems(path)
    if n == 1:
        (problem,) = problems
        assert problem.message == "edge from segment 's0' to itself"
        return
    (problem,) = problems
    assert problem.message.startswith("ordering edges form a cycle: s0 -> ")
    assert problem.field == f"edges[{len(edges) - 1}]"
    assert lines[problem.line - 1].startswith("  - source: s")


@SETTINGS
@given(task=task_graphs(), data=st.data())
def test_wrong_type(task: TaskGraph, data: st.DataObject, tmp_path: Path) -> None:
    path, lines = _write(task, tmp_path)
    k = data.draw(st.integers(0, len(task.segments) - 1))
    line = _segment_line(lines, f"s{k}", "label")
    lines[line - 1] = "    label: [1, 2]"
    path.write_text("\n".join(lines) + "\n")
    (problem,) = _problems(path)
    assert (problem.line, problem.field) == (line, f"segments[{k}].label")
    assert problem.message == "Input should be a valid string"


@SETTINGS
@given(task=task_graphs(), data=st.data())
def test_missing_field(task: TaskGraph, data: st.DataObject, tmp_path: Path) -> None:
    path, lines = _write(task, tmp_path)
    k = data.draw(st.integers(0, len(task.segments) - 1))
    line = _segment_line(lines, f"s{k}", "label")
    del lines[line - 1]
    path.write_text("\n".join(lines) + "\n")
    (problem,) = _problems(path)
    assert problem.field == f"segments[{k}].label"
    assert problem.message == "required field is missing"
    assert problem.line == lines.index(f"  - id: s{k}") + 1


@SETTINGS
@given(task=task_graphs(), data=st.data())
def test_unknown_skill(task: TaskGraph, data: st.DataObject, tmp_path: Path) -> None:
    path, lines = _write(task, tmp_path)
    k = data.draw(st.integers(0, len(task.segments) - 1))
    line = _segment_line(lines, f"s{k}", "skill")
    lines[line - 1] = "    skill: teleport@1"
    path.write_text("\n".join(lines) + "\n")
    (problem,) = _problems(path)
    assert (problem.line, problem.field) == (line, f"segments[{k}].skill")
    assert problem.message.startswith("unknown skill 'teleport@1'")


@SETTINGS
@given(task=task_graphs(), data=st.data())
def test_duplicate_id(task: TaskGraph, data: st.DataObject, tmp_path: Path) -> None:
    if len(task.segments) < 2:
        return
    path, lines = _write(task, tmp_path)
    k = data.draw(st.integers(1, len(task.segments) - 1))
    line = lines.index(f"  - id: s{k}") + 1
    lines[line - 1] = "  - id: s0"
    path.write_text("\n".join(lines) + "\n")
    first = _problems(path)[0]
    assert (first.line, first.field) == (line, f"segments[{k}].id")
    assert first.message == "duplicate segment id 's0' (also segments[0])"


@SETTINGS
@given(task=task_graphs(), data=st.data())
def test_bad_yaml_syntax(task: TaskGraph, data: st.DataObject, tmp_path: Path) -> None:
    path, lines = _write(task, tmp_path)
    k = data.draw(st.integers(0, len(task.segments) - 1))
    line = _segment_line(lines, f"s{k}", "label")
    lines[line - 1] = "    label: [unclosed"
    path.write_text("\n".join(lines) + "\n")
    (problem,) = _problems(path)
    assert "YAML syntax" in str(problem)
    assert line <= int(str(problem).split(":")[1]) <= line + 2
