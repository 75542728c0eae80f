"""``lfdc run`` and ``lfdc eval`` end to end through the command line."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from lfdc.cli import app

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
runner = CliRunner()


def test_run_random_scene_and_record(tmp_path: Path) -> None:
    video = tmp_path / "run.mp4"
    result = runner.invoke(
        app,
        ["run", str(EXAMPLES / "intruder_attack.yaml"), "--seed", "5", "--robots", "3",
         "--record", str(video), "--quiet"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "success" in result.output and "s_encircle" in result.output
    assert video.stat().st_size > 10_000


def test_run_a_scene_file(tmp_path: Path) -> None:
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.scene import save_scene

    scene = save_scene(generate_scene("intruder_attack", 8, 4), tmp_path / "scene.yaml")
    result = runner.invoke(
        app, ["run", str(EXAMPLES / "intruder_attack.yaml"), "--scene", str(scene), "--quiet"]
    )
    assert result.exit_code == 0, result.output
    assert "0,1,2,3" in result.output


def test_run_failure_exits_1_with_the_segment(tmp_path: Path) -> None:
    from lfdc.robot import RobotModel
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.scene import save_scene

    scene = generate_scene("intruder_attack", 8, 3)
    scene.robots[0] = scene.robots[0].model_copy(
        update={"params": RobotModel(drive_force_n=1e-6, drive_torque_nm=1e-9)}
    )
    path = save_scene(scene, tmp_path / "blocked.yaml")
    result = runner.invoke(
        app, ["run", str(EXAMPLES / "intruder_attack.yaml"), "--scene", str(path), "--quiet"]
    )
    assert result.exit_code == 1
    assert isinstance(result.exception, Exception) and "s_encircle" in str(result.exception)


def test_eval_writes_json(tmp_path: Path) -> None:
    out = tmp_path / "eval.json"
    result = runner.invoke(
        app,
        ["eval", str(EXAMPLES / "intruder_attack.yaml"), "--trials", "2", "--seed", "3",
         "--json", str(out), "--workers", "1"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    data = json.loads(out.read_text())
    assert data["success_rate"] == 1.0 and len(data["trials"]) == 2
    assert "success rate 100.0%" in result.output


def test_run_and_eval_of_an_unlearned_skill_stop_before_tick_0_with_the_advice(
    tmp_path: Path,
) -> None:
    import subprocess
    import sys

    task = EXAMPLES / "object_transport.yaml"
    for command in (["run", str(task), "--quiet"], ["eval", str(task), "--trials", "2"]):
        proc = subprocess.run(
            [sys.executable, "-m", "lfdc", *command, "--skills", str(tmp_path / "store")],
            capture_output=True, text=True, timeout=120,
        )  # fmt: skip
        assert proc.returncode == 1, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in proc.stderr
        assert "skill 'transport@1' (segment 's_transport') is not learned yet" in lines[0]
        assert f"lfdc learn {task} --demos DIR --skill transport" in lines[0]
