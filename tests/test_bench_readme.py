"""README.md's results tables are the ones bench/readme_tables.py writes from bench/results."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _module():
    spec = importlib.util.spec_from_file_location(
        "readme_tables", ROOT / "bench" / "readme_tables.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_tables_match_the_results_files() -> None:
    tables = _module()
    assert tables.current((ROOT / "README.md").read_text()) == tables.render(), (
        "README.md's results tables are stale: run python bench/readme_tables.py"
    )


def test_the_tables_quote_the_files_not_old_hand_copied_figures() -> None:
    text = _module().render()
    assert "physics-contact F1 0.72" in text  # compiler.json, default camera
    vision = json.loads((ROOT / "bench" / "results" / "vision.json").read_text())["cases"]
    every = min(c["frames_all_robots_tracked"] for c in vision.values())
    assert (
        f"{100 * every:.1f} % of frames with every robot tracked" in text
    )  # not the per-robot rate
    assert "commit not recorded" in text or "commit `" in text
