"""The cost of running trials on a Ray cluster instead of the local pool (writes
bench/results/ray.json).

One run, one machine: ``--trials`` (300) state-sensing trials of the intruder-attack example
on the local process pool (2 workers), then on a local Ray cluster of 2 CPUs (``ray start
--head`` on 127.0.0.1, started here unless ``--ray ADDRESS`` names one): a cold run (a new
driver: connecting, shipping the lfdc package, starting and importing the workers) and a
warm one, then the pool again. The pool's time is the mean of its two runs; the ratios are
Ray's wall time over it (target: cold at most 1.3). The trials must be identical (wall times
aside) wherever they ran. The load average is recorded before and after: the machine is
shared, and the ratios are what to compare.

Run: ``python bench/bench_ray.py [--trials 300] [--seed 0] [--ray ADDRESS]``
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from contextlib import nullcontext
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import provenance

from lfdc.dsl.taskfile import load_task
from lfdc.files import atomic_write_text
from lfdc.runtime.backend import Backend, connect_backend
from lfdc.runtime.evaluate import EvalReport, evaluate
from lfdc.runtime.local_cluster import local_ray_cluster

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "ray.json"
TASK = ROOT / "examples" / "intruder_attack.yaml"
TARGET_RATIO = 1.3  # issue 23: Ray's wall time at most 1.3x the pool's on this machine
WORKERS = 2


def _key(report: EvalReport) -> list[tuple[Any, ...]]:
    return [
        (t.index, t.scene_seed, t.outcome, t.sim_time_s, json.dumps(t.metrics, sort_keys=True))
        for t in report.trials
    ]


def _timed(run: Any) -> tuple[EvalReport, float]:
    t0 = time.perf_counter()
    report = run()
    return report, time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ray", default=None, help="an existing cluster; default: start one")
    args = parser.parse_args()
    task = load_task(TASK).task
    load_before = os.getloadavg()

    def pool() -> EvalReport:
        return evaluate(task, trials=args.trials, seed=args.seed, sensing="state", workers=WORKERS)

    pool_1, pool_1_s = _timed(pool)
    print(f"pool: {pool_1_s:.1f} s", flush=True)
    started = nullcontext(None) if args.ray else local_ray_cluster(cpus=WORKERS)
    with started as cluster:
        backend = Backend(ray_address=args.ray or cluster.address)  # type: ignore[union-attr]

        def on_ray() -> EvalReport:
            return evaluate(task, trials=args.trials, seed=args.seed, sensing="state",
                            backend=backend)  # fmt: skip

        t0 = time.perf_counter()
        connect_backend(backend)
        connect_s = time.perf_counter() - t0
        ray_cold, cold_s = _timed(on_ray)
        cold_s += connect_s
        print(f"ray cold: {cold_s:.1f} s", flush=True)
        ray_warm, warm_s = _timed(on_ray)
        print(f"ray warm: {warm_s:.1f} s", flush=True)
        import ray

        ray.shutdown()
    pool_2, pool_2_s = _timed(pool)
    print(f"pool again: {pool_2_s:.1f} s", flush=True)
    pool_s = (pool_1_s + pool_2_s) / 2
    identical = _key(pool_1) == _key(ray_cold) == _key(ray_warm) == _key(pool_2)
    results = {
        **provenance(),
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "task_file": str(TASK.relative_to(ROOT)),
        "sensing": "state",
        "trials": args.trials,
        "seed": args.seed,
        "workers": WORKERS,
        "cluster": args.ray or f"local ray start --head, {WORKERS} CPUs, 127.0.0.1",
        "pool_wall_s": [round(pool_1_s, 2), round(pool_2_s, 2)],
        "ray_cold_wall_s": round(cold_s, 2),
        "ray_connect_s": round(connect_s, 2),  # part of the cold run: ray.init, lfdc shipped
        "ray_warm_wall_s": round(warm_s, 2),
        "ratio_cold": round(cold_s / pool_s, 3),
        "ratio_warm": round(warm_s / pool_s, 3),
        "overhead_per_trial_ms_cold": round(1000 * (cold_s - pool_s) / args.trials, 2),
        "overhead_per_trial_ms_warm": round(1000 * (warm_s - pool_s) / args.trials, 2),
        "target_ratio": TARGET_RATIO,
        "target_met_cold": cold_s / pool_s <= TARGET_RATIO,
        "retried_jobs": [ray_cold.extra["retried_jobs"], ray_warm.extra["retried_jobs"]],
        "identical_trials": identical,
        "success_rate": pool_1.success_rate,
    }
    atomic_write_text(OUT, json.dumps(results, indent=2) + "\n")
    print(json.dumps({k: v for k, v in results.items() if k not in ("machine",)}, indent=2))
    return 0 if identical else 1


if __name__ == "__main__":
    raise SystemExit(main())
