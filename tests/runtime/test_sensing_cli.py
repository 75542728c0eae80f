"""``--sensing`` and ``--faults`` on ``lfdc run`` and ``lfdc eval``."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from lfdc.cli import app

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
runner = CliRunner()


def test_eval_with_camera_sensing_and_a_fault_records_both(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    result = runner.invoke(
        app,
        ["eval", str(EXAMPLES / "intruder_attack.yaml"), "--trials", "2", "--seed", "40",
         "--robots", "3", "--workers", "1", "--faults", "stuck", "--json", str(out)],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    doc = json.loads(out.read_text())
    assert doc["sensing"] == "camera" and doc["faults"] == ["stuck"]
    assert doc["n_trials"] == 2


def test_run_with_state_sensing(tmp_path: Path) -> None:
    result = runner.invoke(
        app,
        ["run", str(EXAMPLES / "intruder_attack.yaml"), "--seed", "5", "--robots", "3",
         "--sensing", "state", "--quiet"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output


def test_a_bad_sensing_or_fault_name_is_one_line_and_exit_1() -> None:
    import subprocess
    import sys

    for extra, word in ((["--sensing", "lidar"], "lidar"), (["--faults", "hand,wind"], "wind")):
        proc = subprocess.run(
            [sys.executable, "-m", "lfdc", "eval", str(EXAMPLES / "intruder_attack.yaml"), *extra],
            capture_output=True,
            text=True,
            check=False,
        )
        assert proc.returncode == 1
        assert "Traceback" not in proc.stderr
        assert word in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
