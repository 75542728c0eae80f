"""``lfdc bench paper --resume``: finished parts are kept as they end and taken back only
when the run's settings are theirs."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from lfdc.bench_paper import paper
from lfdc.bench_paper.parts import PartStore
from lfdc.bench_paper.tables import TABLE_I

MADE = {"commit": "abc", "machine": {"cpu_count": 2}}


def test_a_kept_part_is_taken_back_only_with_resume_and_the_same_settings(
    tmp_path: Path,
) -> None:
    settings = {"trials": 30, "seed": 1000}
    store = PartStore(tmp_path, settings, MADE, resume=True)
    calls: list[str] = []

    def compute() -> dict:
        calls.append("ran")
        return {"status": "ran", "success_rate": 0.9}

    first = store.run("intruder_3-method", compute, log=calls.append)
    again = store.run("intruder_3-method", compute, log=calls.append)
    assert calls[0] == "ran" and calls[1].startswith("intruder_3-method: resumed (made at abc)")
    assert first == {"status": "ran", "success_rate": 0.9}
    assert again["success_rate"] == 0.9 and again["resumed_from"]["part"] == "intruder_3-method"
    assert again["resumed_from"]["load_average"]  # when and under what load it was made
    assert store.summary()["count"] == 1 and store.summary()["commits"] == {"abc": 1}
    assert store.summary()["resumed"] == 1  # the second call's
    other = PartStore(tmp_path, {**settings, "trials": 4}, MADE, resume=True)
    assert other.get("intruder_3-method") is None
    assert PartStore(tmp_path, settings, MADE, resume=False).get("intruder_3-method") is None


def test_a_part_that_cannot_run_is_not_kept_and_a_torn_file_is_not_taken(
    tmp_path: Path,
) -> None:
    store = PartStore(tmp_path, {}, MADE, resume=True)
    store.run("sorting-method", lambda: {"status": "cannot run yet", "reason": "x"}, print)
    assert not store.path("sorting-method").exists() and store.summary()["count"] == 0
    store.path("transport-method-seed0").write_text('{"format": "lfdc-bench-paper-part/1", ')
    assert store.get("transport-method-seed0") is None
    assert list(tmp_path.glob("*.json")) == [store.path("transport-method-seed0")]


def test_kept_baseline_trainings_are_not_trained_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    row = next(r for r in TABLE_I if r.family == "intruder_attack" and r.needs is None)
    cfg = paper.PaperConfig(out=tmp_path, trials=1, quick=True, workers=1)
    first = paper._baselines([(row, 1000)], cfg, cfg.parts(MADE), log=print)[row.key]
    kept = sorted(p.name for p in (tmp_path / "parts").iterdir())
    assert kept == [f"{row.key}-baseline-seed{s}.json" for s in (0, 1, 2)]

    def no_training(*args: object, **kwargs: object) -> None:
        raise AssertionError("a kept training was run again")

    monkeypatch.setattr(paper, "run_jobs", no_training)
    resumed = paper.PaperConfig(out=tmp_path, trials=1, quick=True, workers=1, resume=True)
    again = paper._baselines([(row, 1000)], resumed, resumed.parts(MADE), log=print)[row.key]
    assert again["spread"] == first["spread"]
    assert [s["trials"] for s in again["seeds"]] == [s["trials"] for s in first["seeds"]]
    doc = json.loads((tmp_path / "parts" / kept[0]).read_text())
    assert doc["settings"] == cfg.settings() and doc["made"]["commit"] == "abc"


def test_ctrl_c_while_learning_stops_the_run_not_just_the_part(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lfdc.bench_paper import learning
    from lfdc.skills_lib.learned import learn_task
    from lfdc.skills_lib.learned.learn import LearningInterrupted

    def interrupted(*args: object, **kwargs: object) -> None:
        raise LearningInterrupted("interrupted after 10 env steps; the checkpoint is in x")

    monkeypatch.setattr(learn_task, "learn_task", interrupted)
    task = tmp_path / "transport.yaml"
    task.write_text("name: t\n")
    with pytest.raises(LearningInterrupted, match="--resume keeps the parts already finished"):
        learning.learn_part(
            task, "full", tmp_path, tmp_path / "skills", learning.QUICK_LEARN, 0, lambda *a: {}
        )


def test_status_says_which_parts_are_kept_and_how_much_training_is_left(
    tmp_path: Path,
) -> None:
    from lfdc.bench_paper.status import run_status

    cfg = paper.PaperConfig(out=tmp_path, trials=2, quick=True, workers=2)
    planned = paper.planned_parts(cfg)
    names = [p.name for p in planned]
    assert len(set(names)) == len(names)
    # Each row's method (contact rows: one part per reward, the baseline per seed), then
    # every baseline seed of the rows that learn no contact skill.
    assert names[0] == "intruder_attack_3-method" and names[-1] == "colour_sorting-baseline-seed2"
    assert "object_transport-baseline-seed0" in names and "colour_sorting-method" in names
    store = cfg.parts(MADE)
    store.put("intruder_attack_3-method", {"status": "ran", "success_rate": 1.0})
    store.put("object_transport-method-seed0", {"status": "ran", "success_rate": 0.9})
    other = paper.PaperConfig(out=tmp_path, trials=30, quick=True).parts(MADE)
    other.put("intruder_attack_5-method", {"status": "ran", "success_rate": 1.0})
    run = tmp_path / "skills" / ".runs" / "transport-abc" / "checkpoint"
    run.mkdir(parents=True)
    (run / "checkpoint.json").write_text('{"env_steps": 1200, "wall_s": 95.5}')

    state = run_status(cfg)
    kept = [p.planned.name for p in state.parts if p.kept]
    assert kept == ["intruder_attack_3-method", "object_transport-method-seed0"]  # not trials=30
    assert state.parts[0].made is not None and state.parts[0].made["commit"] == "abc"
    learning = [p for p in state.to_run if not p.parallel and p.training_s]
    baselines = [p for p in state.to_run if p.parallel]
    assert len(baselines) == 15  # four behaviour rows and sorting, three seeds, two at a time
    assert state.training_left_s() == pytest.approx(
        len(learning) * cfg.learn.budget_s + 8 * cfg.budget.wall_budget_s
    )
    assert [(c.folder, c.env_steps, c.wall_s) for c in state.checkpoints] == [
        ("transport-abc", 1200, 95.5)
    ]


def test_lfdc_bench_paper_status_prints_the_parts_and_runs_nothing(tmp_path: Path) -> None:
    import subprocess
    import sys

    cfg = paper.PaperConfig(out=tmp_path, trials=2, quick=True)
    cfg.parts(MADE).put("intruder_attack_3-method", {"status": "ran", "success_rate": 1.0})
    before = sorted(tmp_path.rglob("*"))
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "bench", "paper", "--quick", "--trials", "2",
         "--out", str(tmp_path), "--status"],
        capture_output=True, text=True, env={**os.environ, "COLUMNS": "200"},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    total = len(paper.planned_parts(cfg))
    assert f"1 of {total} parts kept" in proc.stdout
    assert "intruder_attack_3-method" in proc.stdout and "to run" in proc.stdout
    assert sorted(tmp_path.rglob("*")) == before  # nothing written, nothing run


def test_the_planned_parts_are_those_the_committed_quick_run_kept(tmp_path: Path) -> None:
    committed = Path(__file__).resolve().parents[1] / "bench" / "results" / "paper_quick.json"
    used = json.loads(committed.read_text())["parts"]["parts"]
    cfg = paper.PaperConfig(out=tmp_path, trials=paper.QUICK_TRIALS, quick=True)
    assert sorted(p.name for p in paper.planned_parts(cfg)) == sorted(used)
