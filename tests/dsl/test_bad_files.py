"""The corpus of bad task files: each gives exactly its expected messages, never a traceback."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from lfdc.dsl.taskfile import validate_task_file

BAD = Path(__file__).resolve().parents[1] / "data" / "bad"
FILES = sorted(BAD.glob("*.yaml"))


def expected(path: Path) -> list[str]:
    prefix = "# expect: "
    lines = path.read_text().splitlines()
    return [f"{path}:{line[len(prefix) :]}" for line in lines if line.startswith(prefix)]


def test_corpus_is_large_enough() -> None:
    assert len(FILES) >= 15


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_bad_file_reports_exact_messages(path: Path) -> None:
    want = expected(path)
    assert want, f"{path.name} has no '# expect:' lines"
    assert [str(p) for p in validate_task_file(path)] == want


@pytest.mark.parametrize("name", ["cycle", "bad_yaml_syntax", "unknown_key", "empty_file"])
def test_cli_prints_messages_and_exits_1(name: str) -> None:
    path = BAD / f"{name}.yaml"
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "validate", str(path)], capture_output=True, text=True
    )
    assert proc.returncode == 1
    assert "Traceback" not in proc.stderr + proc.stdout
    assert proc.stdout.splitlines() == expected(path)
