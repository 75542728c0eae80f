"""The cost of running trials on a Ray cluster instead of the local pool (writes
bench/results/ray.json).

One run, one machine: ``--trials`` (300) state-sensing trials of the intruder-attack example
on the local process pool (2 workers) and on a local Ray cluster of 2 CPUs (``ray start
--head`` on 127.0.0.1, started here unless ``--ray ADDRESS`` names one), in ``--rounds`` (5)
interleaved rounds: each round runs the pool, then Ray cold (a new driver connection:
connecting, the lfdc check or shipping, the job's fresh workers starting and importing), then
Ray warm (the same connection again), then disconnects. The ratios are Ray's median wall time
over the pool's median (target: cold at most 1.3); every round's times are kept. The trials
must be identical (wall times aside) wherever they ran. The load average is recorded before
and after: the machine is shared, and the ratios are what to compare.

Run: ``python bench/bench_ray.py [--trials 300] [--rounds 5] [--seed 0] [--ray ADDRESS]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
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
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--ray", default=None, help="an existing cluster; default: start one")
    args = parser.parse_args()
    task = load_task(TASK).task
    load_before = os.getloadavg()

    def pool() -> EvalReport:
        return evaluate(task, trials=args.trials, seed=args.seed, sensing="state", workers=WORKERS)

    reports: list[EvalReport] = []
    times: dict[str, list[float]] = {"pool": [], "connect": [], "cold": [], "warm": []}
    started = nullcontext(None) if args.ray else local_ray_cluster(cpus=WORKERS)
    with started as cluster:
        import ray  # after the cluster's start: it sets what Ray reads on import

        backend = Backend(ray_address=args.ray or cluster.address)  # type: ignore[union-attr]

        def on_ray() -> EvalReport:
            return evaluate(task, trials=args.trials, seed=args.seed, sensing="state",
                            backend=backend)  # fmt: skip

        for k in range(args.rounds):
            report, pool_s = _timed(pool)
            t0 = time.perf_counter()
            connect_backend(backend)
            connect_s = time.perf_counter() - t0
            cold, cold_s = _timed(on_ray)
            warm, warm_s = _timed(on_ray)
            ray.shutdown()  # the next round's connection is a new driver: cold again
            reports += [report, cold, warm]
            for name, s in zip(times, (pool_s, connect_s, cold_s + connect_s, warm_s), strict=True):
                times[name].append(round(s, 2))
            print(f"round {k}: pool {pool_s:.1f} s, ray cold {cold_s + connect_s:.1f} s "
                  f"(connect {connect_s:.1f}), warm {warm_s:.1f} s", flush=True)  # fmt: skip
    median = {name: statistics.median(ts) for name, ts in times.items()}
    identical = all(_key(r) == _key(reports[0]) for r in reports)
    results = {
        **provenance(),
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "task_file": str(TASK.relative_to(ROOT)),
        "sensing": "state",
        "trials": args.trials,
        "rounds": args.rounds,
        "seed": args.seed,
        "workers": WORKERS,
        "cluster": args.ray or f"local ray start --head, {WORKERS} CPUs, 127.0.0.1",
        "pool_wall_s": times["pool"],
        "ray_cold_wall_s": times["cold"],  # each includes its connect
        "ray_connect_s": times["connect"],  # ray.init and the lfdc check (or shipping)
        "ray_warm_wall_s": times["warm"],
        "median_wall_s": {name: round(m, 2) for name, m in median.items()},
        "ratio_cold": round(median["cold"] / median["pool"], 3),
        "ratio_warm": round(median["warm"] / median["pool"], 3),
        "overhead_per_trial_ms_cold": round(
            1000 * (median["cold"] - median["pool"]) / args.trials, 2
        ),
        "overhead_per_trial_ms_warm": round(
            1000 * (median["warm"] - median["pool"]) / args.trials, 2
        ),
        "target_ratio": TARGET_RATIO,
        "target_met_cold": median["cold"] / median["pool"] <= TARGET_RATIO,
        "retried_jobs": [r.extra["retried_jobs"] for r in reports if "retried_jobs" in r.extra],
        "identical_trials": identical,
        "success_rate": reports[0].success_rate,
    }
    atomic_write_text(OUT, json.dumps(results, indent=2) + "\n")
    print(json.dumps({k: v for k, v in results.items() if k not in ("machine",)}, indent=2))
    return 0 if identical else 1


if __name__ == "__main__":
    raise SystemExit(main())
