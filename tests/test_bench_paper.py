"""``lfdc bench paper``: the regression rule, the report, and the --quick run end to end."""

from __future__ import annotations

import copy
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lfdc.bench_paper.compare import regressions, success_rates
from lfdc.bench_paper.report import bar_chart, markdown
from lfdc.bench_paper.tables import TABLE_I, TABLE_II

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "bench" / "results" / "paper_quick.json"


def committed() -> dict:
    return json.loads(COMMITTED.read_text())


def test_the_committed_quick_results_hold_every_row_of_both_tables() -> None:
    d = committed()
    assert [r["key"] for r in d["table_i"]] == [r.key for r in TABLE_I]
    assert set(d["table_ii"]) == set(TABLE_II)
    assert d["commit"] and d["classifier"].startswith("segment_skills@")
    for row in d["table_i"]:
        for part in ("method", "baseline"):
            p = row[part]
            assert p["status"] in {"ran", "cannot run yet"}
            if p["status"] == "ran":
                assert 0.0 <= p["success_rate"] <= 1.0
            else:
                assert p["reason"]
    behaviour = [r for r in d["table_i"] if r["family"] in {"intruder_attack", "leader_follower"}]
    for row in behaviour:
        assert len(row["baseline"]["seeds"]) == 3
        assert "batch_size" in row["baseline"]["seeds"][0]["sb3_hyperparameters"]
        assert len(row["method"]["trials"]) == d["config"]["trials"]


def test_a_drop_of_more_than_ten_points_is_a_regression_and_ten_is_not() -> None:
    before = committed()
    key = next(k for k in success_rates(before) if k.endswith("/method"))
    row_key = key.split("/")[0]
    next(r for r in before["table_i"] if r["key"] == row_key)["method"]["success_rate"] = 0.5
    for drop, flagged in ((0.10, False), (0.11, True)):
        now = copy.deepcopy(before)
        next(r for r in now["table_i"] if r["key"] == row_key)["method"]["success_rate"] = (
            0.5 - drop
        )
        assert bool(regressions(now, before)) is flagged
    gone = copy.deepcopy(before)
    next(r for r in gone["table_i"] if r["key"] == row_key)["method"] = {
        "status": "cannot run yet", "reason": "x", "success_rate": None,
    }  # fmt: skip
    assert any("not now" in line for line in regressions(gone, before))


def test_the_report_sets_every_row_beside_the_papers_numbers(tmp_path: Path) -> None:
    d = committed()
    text = markdown(d)
    for row in TABLE_I:
        assert row.label in text
        assert f"{100 * row.paper_method:.0f} %" in text
    for family, conditions in TABLE_II.items():
        for name, rate in conditions.items():
            assert f"| {family} | {name} |" in text and f"{100 * rate:.0f} %" in text
    assert "cannot run yet" not in text  # every row of both tables runs
    png = bar_chart(d, tmp_path / "chart.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_out_that_is_a_file_is_one_line_and_exit_1(tmp_path: Path) -> None:
    f = tmp_path / "f"
    f.write_text("x")
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "bench", "paper", "--quick", "--out", str(f)],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert proc.returncode == 1
    assert proc.stderr.strip().count("\n") == 0 and "must be a folder" in proc.stderr


@pytest.mark.slow
def test_quick_run_writes_every_part_and_does_not_fall_below_the_committed_results(
    tmp_path: Path,
) -> None:
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "bench", "paper", "--quick", "--out", str(tmp_path),
         "--compare", str(COMMITTED)],
        capture_output=True, text=True, cwd=ROOT, timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert time.perf_counter() - t0 < 600  # the CI limit
    d = json.loads((tmp_path / "results.json").read_text())
    assert [r["key"] for r in d["table_i"]] == [r.key for r in TABLE_I]
    assert "cannot run yet" not in (tmp_path / "report.md").read_text()
    assert (tmp_path / "success_rates.png").stat().st_size > 0
    for video in d["videos"].values():
        assert (tmp_path / video).stat().st_size > 0
    # --status knows every part the run keeps, by the names it keeps them under
    from lfdc.bench_paper.paper import QUICK_TRIALS, PaperConfig, planned_parts
    from lfdc.bench_paper.status import run_status

    cfg = PaperConfig(out=tmp_path, trials=QUICK_TRIALS, quick=True)
    assert run_status(cfg).to_run == []
    names = sorted(p.name for p in planned_parts(cfg))
    assert sorted(p.stem for p in (tmp_path / "parts").glob("*.json")) == names
    # --resume: every part comes back from OUT/parts, nothing learns or trains again
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "bench", "paper", "--quick", "--out", str(tmp_path),
         "--resume"],
        capture_output=True, text=True, cwd=ROOT, timeout=900,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    again = json.loads((tmp_path / "results.json").read_text())
    assert success_rates(again) == success_rates(d)
    kept = len(list((tmp_path / "parts").glob("*.json")))
    assert proc.stderr.count(": resumed") == kept > 0


def test_baseline_trainings_are_backend_jobs_each_in_its_own_model_folder() -> None:
    from lfdc.bench_paper.baseline_fair import FairBudget, train_and_eval
    from lfdc.runtime.backend import Backend, run_jobs

    tiny = FairBudget(wall_budget_s=60.0, max_steps=60, learning_starts=20)
    outcome = run_jobs(
        train_and_eval,
        [("intruder_attack", 3, seed, 1000, 1, tiny) for seed in (0, 1)],
        backend=Backend(workers=1),
    )
    assert [run["train_seed"] for run in outcome.results] == [0, 1]
    assert all(run["budget_used"]["env_steps"] <= 60 for run in outcome.results), outcome
    assert [len(run["trials"]) for run in outcome.results] == [1, 1]
