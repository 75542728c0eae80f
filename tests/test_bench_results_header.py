"""Every results file starts with where it was made: commit, machine, classifier, time."""

from __future__ import annotations

import importlib.util
import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "bench"


def _machine_module():
    spec = importlib.util.spec_from_file_location("bench_machine", BENCH / "machine.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_results_are_written_under_the_provenance_header(tmp_path: Path) -> None:
    out = tmp_path / "nested" / "x.json"
    _machine_module().write_results(out, {"cases": [1, 2]}, load_avg=0.5)
    doc = json.loads(out.read_text())
    assert re.fullmatch(r"[0-9a-f]{40}(\+dirty)?|unknown", doc["commit"])
    assert doc["machine"]["cpu_count"] >= 1 and doc["machine"]["load_avg"] == 0.5
    assert doc["classifier"] and doc["date_utc"].endswith("Z")
    assert doc["cases"] == [1, 2]
    assert [p.name for p in out.parent.iterdir()] == ["x.json"]  # no temporary file left


@pytest.mark.parametrize("script", sorted(p.name for p in BENCH.glob("bench_*.py")))
def test_every_benchmark_writes_its_results_with_the_header(script: str) -> None:
    # A results file without its commit cannot be quoted in README (it says so).
    source = (BENCH / script).read_text()
    assert "write_results(" in source or "provenance()" in source, (
        f"bench/{script} writes a results file without bench/machine.py's header"
    )
