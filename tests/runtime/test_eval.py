"""``evaluate``: deterministic per trial seed, parallel or not, and its JSON."""

from __future__ import annotations

import json
from pathlib import Path

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.evaluate import SEED_DERIVATION, evaluate, trial_seed

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_trial_seed_derivation() -> None:
    assert trial_seed(10, 3) == 13
    assert "seed + i" in SEED_DERIVATION


def test_parallel_and_serial_give_the_same_trials(tmp_path: Path) -> None:
    task = load_task(EXAMPLES / "intruder_attack.yaml").task
    serial = evaluate(task, trials=2, seed=40, robots=4, workers=1)
    parallel = evaluate(task, trials=2, seed=40, robots=4, workers=2)
    key = [(t.index, t.scene_seed, t.outcome, t.sim_time_s, t.metrics) for t in serial.trials]
    assert key == [
        (t.index, t.scene_seed, t.outcome, t.sim_time_s, t.metrics) for t in parallel.trials
    ]
    assert [t.scene_seed for t in serial.trials] == [40, 41]
    assert serial.success_rate == 1.0
    out = serial.save(tmp_path / "r.json")
    data = json.loads(out.read_text())
    assert data["success_rate"] == 1.0 and data["seed"] == 40 and data["robots"] == 4
    assert {"scene_seed", "outcome", "reason", "sim_time_s"} <= set(data["trials"][0])
