"""The command line as a user runs it: exit codes, JSON output, drawings, start-up weight."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "object_transport.yaml"


def lfdc(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "lfdc", *args], capture_output=True, text=True)


def test_validate_clean_file() -> None:
    proc = lfdc("validate", str(EXAMPLE))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip() == f"{EXAMPLE}: ok"


def test_validate_json(tmp_path: Path) -> None:
    bad = tmp_path / "t.yaml"
    bad.write_text(EXAMPLE.read_text().replace("skill: detach@1", "skill: detatch@1"))
    proc = lfdc("validate", "--json", str(bad))
    assert proc.returncode == 1
    report = json.loads(proc.stdout)
    assert report["ok"] is False
    (problem,) = report["problems"]
    assert problem["field"] == "segments[3].skill"
    assert problem["message"].startswith("unknown skill 'detatch@1' (did you mean 'detach@1'?)")
    assert bad.read_text().splitlines()[problem["line"] - 1].strip() == "skill: detatch@1"


def test_missing_file_is_one_line_error(tmp_path: Path) -> None:
    proc = lfdc("inspect", str(tmp_path / "nope.yaml"))
    assert proc.returncode == 1
    assert proc.stderr.strip() == f"error: {tmp_path / 'nope.yaml'}: no such file"


def test_inspect_prints_tables_and_draws_graph(tmp_path: Path) -> None:
    png = tmp_path / "g.png"
    proc = lfdc("inspect", str(EXAMPLE), "--graph", str(png))
    assert proc.returncode == 0, proc.stderr
    for word in ("roles", "segments", "interaction keypoints", "s_transport", "pushers"):
        assert word in proc.stdout
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_validate_imports_no_heavy_library() -> None:
    code = (
        f"import sys; sys.argv=['lfdc','validate',{str(EXAMPLE)!r}]\n"
        "import lfdc.cli\n"
        "try:\n    lfdc.cli.main()\nexcept SystemExit:\n    pass\n"
        "heavy=[m for m in ('torch','cv2','casadi','pymunk','stable_baselines3','matplotlib','sklearn') if m in sys.modules]\n"
        f"print(heavy)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stdout.strip().splitlines()[-1] == "[]"
