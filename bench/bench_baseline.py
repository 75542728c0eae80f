"""The paper's naive-SAC baseline on the behaviour tasks (writes bench/results/baseline.json).

Trains SB3 SAC (MLP 64x64, hand-made rewards, :mod:`lfdc.runtime.baseline`) for intruder
attack with 3 and 5 robots and leader follower with 3 and 4 robots, each for ``--steps``
env steps, then evaluates each model on 30 randomised trials judged by the same success
checks as the runtime. The evaluation scenes are the ones ``bench/bench_behaviour.py`` uses
(seed ``--seed + 1000 k`` for case ``k``), so both methods face the very same scenes; no
training scene is among them. The paper's baseline reports 60 / 38 / 65 / 58 %.

Two cases train at once, one per core (FINDINGS.md: two SAC runs in parallel each keep full
speed), each torch single-threaded. The default budget (40k env steps per case, plus the two
even-gap variants) takes ~10-15 minutes on the 2-core machine.

Run: ``python bench/bench_baseline.py [--steps 40000] [--trials 30] [--workers 2]``
"""

from __future__ import annotations

import argparse
import multiprocessing
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import write_results

OUT = Path(__file__).parent / "results" / "baseline.json"
# (family, robots, the paper's baseline success rate, Table I)
CASES = [
    ("intruder_attack", 3, 0.60),
    ("intruder_attack", 5, 0.38),
    ("leader_follower", 3, 0.65),
    ("leader_follower", 4, 0.58),
]
# Not the paper's baseline: the intruder cases again with an even-gap term in the reward
# (RewardWeights.gap), to show how much of the failure is the proximity reward's blindness
# to spacing (a policy optimal for proximity alone fails the ring check's even gaps).
GAP_WEIGHT = 1.0
# Which part of the shared success check failed, by the words of its reason.
FAILURE_KINDS = {
    "from the target": "a robot off the ring radius",
    "uneven ring": "uneven angular gaps",
    "convex hull": "target outside the robots' hull",
    "strayed": "a robot off its line slot",
}
MEDIAN_METRICS = ("max_radius_error_m", "mean_radius_m", "max_gap_error_rad", "max_slot_error_m")


def _case(
    k: int,
    family: str,
    robots: int,
    steps: int,
    train_seed: int,
    eval_seed: int,
    trials: int,
    models: str,
    gap_weight: float = 0.0,
) -> dict[str, Any]:
    """Train and evaluate one case in a worker process."""
    import numpy as np

    from lfdc.runtime.baseline.rewards import RewardWeights
    from lfdc.runtime.baseline.train import TrainConfig, evaluate_baseline, train_baseline

    tag = f"_gap{gap_weight:g}" if gap_weight else ""
    path = Path(models) / f"baseline_{family}_{robots}{tag}.zip"
    t0 = time.perf_counter()
    config = TrainConfig(family, robots, steps, seed=train_seed)
    manifest = train_baseline(config, path, weights=RewardWeights(gap=gap_weight))
    report = evaluate_baseline(path, trials=trials, seed=eval_seed)
    reasons: dict[str, int] = {}
    for t in report.trials:
        if t.outcome != "success":
            key = next((v for k, v in FAILURE_KINDS.items() if k in t.reason), t.reason)
            reasons[key] = reasons.get(key, 0) + 1
    medians = {
        f"median_{k}": round(float(np.median([t.metrics[k] for t in report.trials])), 4)
        for k in MEDIAN_METRICS
        if all(k in t.metrics for t in report.trials)
    }
    return {
        "family": family,
        "robots": robots,
        "train_seed": train_seed,
        "eval_seed": eval_seed,
        "budget": manifest.to_json()["budget"],
        "train_steps_per_s": round(manifest.env_steps / manifest.train_wall_s, 1),
        "train_success_rate": round(manifest.train_success_rate, 4),
        "config": manifest.config.to_json(),
        "reward_weights": manifest.weights.to_json(),
        "n_trials": len(report.trials),
        "successes": report.successes,
        "success_rate": round(report.success_rate, 4),
        "eval_wall_s": round(report.wall_s, 2),
        "case_wall_s": round(time.perf_counter() - t0, 2),
        "failure_kinds": reasons,
        **medians,
        "trials": [
            {
                "scene_seed": t.scene_seed,
                "outcome": t.outcome,
                "reason": t.reason,
                "metrics": t.metrics,
            }
            for t in report.trials
        ],
    }


def _radial_ceiling(robots: int, seed: int, trials: int) -> float:
    """Success rate of the proximity reward's optimum: each robot straight onto the ring.

    Every robot's start, projected radially onto the 0.12 m ring around the intruder, is
    where a policy ideal for the distance-only reward would stop; the ring check then asks
    for even gaps, which that reward never pays for.
    """
    import numpy as np

    from lfdc.runtime.baseline.env import RING_RADIUS_M
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.success import encircled

    ok = 0
    for i in range(trials):
        scene = generate_scene("intruder_attack", seed + i, robots)
        target = np.array([scene.objects[0].x, scene.objects[0].y])
        starts = np.array([[r.x, r.y] for r in scene.robots])
        d = starts - target
        ring = target + RING_RADIUS_M * d / np.linalg.norm(d, axis=1)[:, None]
        ok += encircled(ring, target, RING_RADIUS_M).success
    return ok / trials


def _line(row: dict[str, Any]) -> str:
    gap = f" (gap weight {row['reward_weights']['gap']:g})" if row["reward_weights"]["gap"] else ""
    paper = row.get("paper_baseline")
    ref = f"  (paper baseline {100 * paper:.0f} %)" if paper is not None else ""
    return (
        f"{row['family']:16s} {row['robots']} robots{gap}: {row['successes']:2d}/{row['n_trials']}"
        f" = {100 * row['success_rate']:5.1f} %{ref}"
        f"  train {row['budget']['env_steps']} steps in {row['budget']['train_wall_s']:.0f} s"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=40_000, help="env steps per case")
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=1000, help="evaluation seed base")
    parser.add_argument("--train-seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--models", type=Path, default=None, help="keep the models here")
    parser.add_argument(
        "--no-gap-variant", action="store_true", help="skip the even-gap reward variant"
    )
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    models_dir = args.models or Path(tempfile.mkdtemp(prefix="lfdc_baseline_"))
    models_dir.mkdir(parents=True, exist_ok=True)
    jobs = [(k, family, robots, 0.0) for k, (family, robots, _) in enumerate(CASES)]
    if not args.no_gap_variant:
        jobs += [
            (k, f, n, GAP_WEIGHT) for k, (f, n, _) in enumerate(CASES) if f == "intruder_attack"
        ]
    t0 = time.perf_counter()
    # spawn: fresh interpreters, so torch's thread pools are not inherited mid-state.
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=args.workers, mp_context=ctx) as pool:
        futures = [
            pool.submit(
                _case,
                k,
                family,
                robots,
                args.steps,
                args.train_seed,
                args.seed + 1000 * k,
                args.trials,
                str(models_dir),
                gap,
            )
            for k, family, robots, gap in jobs
        ]
        rows = [f.result() for f in futures]
    main_rows, variant_rows = rows[: len(CASES)], rows[len(CASES) :]
    for row, (family, robots, paper) in zip(main_rows, CASES, strict=True):
        row["paper_baseline"] = paper
        if family == "intruder_attack":
            row["radial_projection_success_rate"] = round(
                _radial_ceiling(robots, row["eval_seed"], args.trials), 4
            )
    for row in rows:
        print(_line(row), flush=True)

    def name(r: dict[str, Any]) -> str:
        gap = f"_gap{r['reward_weights']['gap']:g}" if r["reward_weights"]["gap"] else ""
        return f"{r['family']}_{r['robots']}{gap}"

    result = {
        "method": "naive SAC (SB3), hand-made rewards, centralised control of all robots",
        "steps_per_case": args.steps,
        "workers": args.workers,
        "total_wall_s": round(time.perf_counter() - t0, 1),
        "seed_derivation": "case k evaluates scenes (seed + 1000 k) + i, as bench_behaviour.py",
        "cases": [{k: v for k, v in r.items() if k != "trials"} for r in main_rows],
        "variant_cases": [{k: v for k, v in r.items() if k != "trials"} for r in variant_rows],
        "trials": {name(r): r["trials"] for r in rows},
    }
    write_results(args.out, result)
    print(f"wrote {args.out} ({result['total_wall_s']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
