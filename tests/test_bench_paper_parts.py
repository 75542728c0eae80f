"""``lfdc bench paper --resume``: finished parts are kept as they end and taken back only
when the run's settings are theirs."""

from __future__ import annotations

import json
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
