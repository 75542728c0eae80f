"""``lfdc bench paper``: every row of the paper's Tables I and II, method against baseline.

Per row: the family's demonstration is recorded (3 robots) and compiled by ``lfdc
compile``'s pipeline, the method is evaluated on randomised scenes, and the fair naive-SAC
baseline (three training seeds) on the very same scenes. Rows whose parts are not in this
build (``lfdc learn``, the stored transport skill) are kept with ``status: cannot run yet``
and the reason, so the tables always have every row.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

from lfdc.bench_paper import capabilities as caps
from lfdc.bench_paper.baseline_fair import (
    FULL_BUDGET,
    QUICK_BUDGET,
    TRAIN_SEEDS,
    FairBudget,
    summarise,
    train_and_eval,
)
from lfdc.bench_paper.provenance import provenance
from lfdc.bench_paper.tables import (
    ABLATIONS,
    DEMO_ROBOTS,
    ROW_SEED_STRIDE,
    TABLE_I,
    TABLE_II,
    TableRow,
)
from lfdc.runtime.backend import Backend, StartMethod, run_jobs

Sensing = Literal["camera", "state"]
RESULTS_FORMAT = "lfdc-bench-paper/1"
# --quick: trials per row (the full run's default is the paper's 30).
QUICK_TRIALS = 4
# The paper's trials per row.
FULL_TRIALS = 30


@dataclass(frozen=True)
class PaperConfig:
    """What ``lfdc bench paper`` runs: trials, budgets, seeds, sensing, where to write."""

    out: Path
    trials: int = FULL_TRIALS
    quick: bool = False
    sensing: Sensing = "state"
    seed: int = 1000
    demo_seed: int = 1
    workers: int = 2
    ray_address: str | None = None  # None: the local pool; "auto" or host:port: Ray

    @property
    def budget(self) -> FairBudget:
        return QUICK_BUDGET if self.quick else FULL_BUDGET

    def backend(self, start_method: StartMethod | None = None) -> Backend:
        """Where the rows' trials and trainings run."""
        return Backend(self.ray_address, self.workers, start_method=start_method)


def _cannot(reason: str) -> dict[str, Any]:
    return {"status": "cannot run yet", "reason": reason, "success_rate": None}


def _compile_demos(families: list[str], cfg: PaperConfig, log: Callable[[str], None]) -> dict:
    """Record and compile one demo per family; the task files are kept in ``out/tasks``."""
    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_demo

    tasks = cfg.out / "tasks"
    tasks.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="lfdc_bench_demo_") as tmp:
        compiled = {}
        for family in families:
            t0 = time.perf_counter()
            video = record_demo(family, cfg.demo_seed, DEMO_ROBOTS, Path(tmp) / f"{family}.mp4")
            path = compile_video(video).save(tasks / f"{family}.yaml")
            compiled[family] = {"task_file": path, "compile_wall_s": time.perf_counter() - t0}
            log(f"compiled {family} from a {DEMO_ROBOTS}-robot demo (seed {cfg.demo_seed})")
    return compiled


def _method(row: TableRow, task_file: Path, seed: int, cfg: PaperConfig) -> dict[str, Any]:
    from lfdc.bench_paper.learning import learn, registry_for
    from lfdc.dsl.taskfile import load_task
    from lfdc.runtime.evaluate import evaluate

    task = load_task(task_file).task
    kwargs: dict[str, Any] = {}
    if caps.eval_sensing_available():
        kwargs["sensing"] = cfg.sensing
    if task.learn:
        skills = cfg.out / "skills"
        why = learn(task_file, skills, cfg.quick, cfg.demo_seed)
        if why is not None:
            return _cannot(why)
        kwargs["registry"] = registry_for(skills)
    report = evaluate(
        task, trials=cfg.trials, seed=seed, robots=row.robots, backend=cfg.backend(), **kwargs
    )
    return {
        "status": "ran",
        "success_rate": round(report.success_rate, 4),
        "successes": report.successes,
        "wall_s": round(report.wall_s, 2),
        "trials": [t.to_json() for t in report.trials],
    }


def _baselines(rows: list[tuple[TableRow, int]], cfg: PaperConfig) -> dict[str, dict]:
    """Every behaviour row's baseline, three seeds each, two trainings at once (one a core)."""
    jobs = [(row, seed, s) for row, seed in rows for s in TRAIN_SEEDS]
    # spawn: fresh interpreters, so torch's thread pools are not inherited mid-state. The
    # models are not kept (each lives in a temporary folder where it trained): the results
    # hold what they did, and the repo stays lean.
    runs = run_jobs(
        train_and_eval,
        [
            (row.family, row.robots or DEMO_ROBOTS, s, seed, cfg.trials, cfg.budget)
            for row, seed, s in jobs
        ],
        backend=cfg.backend(start_method="spawn"),
    ).results
    out: dict[str, dict] = {}
    for row, _seed in rows:
        mine = [r for (j_row, _, _), r in zip(jobs, runs, strict=True) if j_row is row]
        out[row.key] = summarise(mine)
    return out


def _ablations(row: TableRow) -> dict[str, Any]:
    paper = TABLE_II[row.family]
    return {
        name: {**_cannot(caps.LEARN_MISSING), "paper_success_rate": paper[name]}
        for name in ABLATIONS
    }


def run_paper(cfg: PaperConfig, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run every row and return the results document (the caller writes it)."""
    from lfdc.bench_paper.replay import record_replay

    t0 = time.perf_counter()
    made = provenance()  # before any work: the commit and tree the run starts from
    learn = caps.learn_command_available()
    runnable = [r for r in TABLE_I if r.needs is None or learn]
    compiled = _compile_demos(list(dict.fromkeys(r.family for r in runnable)), cfg, log)
    seeds = {row.key: cfg.seed + ROW_SEED_STRIDE * k for k, row in enumerate(TABLE_I)}
    rows: list[dict[str, Any]] = []
    for row in TABLE_I:
        entry: dict[str, Any] = {
            "key": row.key,
            "family": row.family,
            "robots": row.robots,
            "label": row.label,
            "eval_seed": seeds[row.key],
            "trials": cfg.trials,
            "paper": {"method": row.paper_method, "baseline": row.paper_baseline},
        }
        if row.family in compiled:
            entry["task_file"] = str(compiled[row.family]["task_file"].relative_to(cfg.out))
            entry["method"] = _method(row, compiled[row.family]["task_file"], seeds[row.key], cfg)
            log(f"{row.label}: method {entry['method']['success_rate']:.0%}")
        else:
            why = caps.TRANSPORT_SKILL_MISSING if row.needs == "transport_skill" else None
            entry["method"] = _cannot(why or caps.LEARN_MISSING)
        if row.needs is not None:
            entry["baseline"] = _cannot(caps.BASELINE_CONTACT_MISSING)
        rows.append(entry)
    behaviour = [(r, seeds[r.key]) for r in TABLE_I if r.needs is None]
    for key, result in _baselines(behaviour, cfg).items():
        entry = next(e for e in rows if e["key"] == key)
        entry["baseline"] = result
        log(f"{entry['label']}: baseline {result['success_rate']:.0%} (3 seeds)")
    videos = {}
    for family, info in compiled.items():
        first = next(e for e in rows if e["family"] == family)
        path = cfg.out / "videos" / f"{family}.mp4"
        videos[family] = str(
            record_replay(info["task_file"], first["eval_seed"], first["robots"], path).relative_to(
                cfg.out
            )
        )
    table_ii = {r.family: _ablations(r) for r in TABLE_I if r.family in TABLE_II}
    return {
        "format": RESULTS_FORMAT,
        **made,
        "config": {
            "trials": cfg.trials,
            "quick": cfg.quick,
            "seed": cfg.seed,
            "demo_seed": cfg.demo_seed,
            "demo_robots": DEMO_ROBOTS,
            "workers": cfg.workers,
            "backend": cfg.backend().kind,
            "seed_derivation": f"row k evaluates scenes (seed + {ROW_SEED_STRIDE} k) + i, "
            "method and baseline alike",
            "baseline_budget": cfg.budget.to_json(),
            "baseline_train_seeds": list(TRAIN_SEEDS),
        },
        "sensing": _sensing_note(cfg.sensing),
        "learn_available": learn,
        "table_i": rows,
        "table_ii": table_ii,
        "videos": videos,
        "wall_s": round(time.perf_counter() - t0, 1),
    }


def _sensing_note(asked: Sensing) -> dict[str, str]:
    if caps.eval_sensing_available():
        return {"mode": asked, "note": "passed to lfdc eval"}
    return {
        "mode": "state",
        "asked": asked,
        "note": "lfdc eval has no --sensing in this build: the method reads the simulator's state",
    }
