"""Success rates of the behaviour tasks, as the paper's Table I reports them
(writes bench/results/behaviour.json).

For intruder attack with 3 and 5 robots and leader follower with 3 and 4 robots, runs
``lfdc eval``-style randomised trials (30 by default, in parallel on every core): each
trial's scene is generated from its own seed, so positions, headings, intruder shapes,
colours and sizes, appearance times and leader routes and speeds all differ from any demo.
Targets (issue 5): intruder 3 robots >= 98 %, 5 robots >= 97 %, leader follower 100 %.
The paper reports 95 / 92 / 100 / 100 % on real robots.

By default each family's task is compiled from one demonstration video: the demo is
recorded with 3 robots (``--demo-seed``), compiled by ``lfdc compile`` (pixels only) and
that one task file runs every case of its family, 5 robots included.

Run: ``python bench/bench_behaviour.py [--trials 30] [--seed 1000] [--demo-seed 1]``
``--examples`` uses the hand-written example task files instead; ``--task F`` uses task
file F for its ``family`` (it may be given once per family).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import provenance

from lfdc.dsl.taskfile import load_task
from lfdc.runtime.evaluate import SEED_DERIVATION, evaluate

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "behaviour.json"
CASES = [
    ("intruder_attack", 3, 0.98, 0.95),
    ("intruder_attack", 5, 0.97, 0.92),
    ("leader_follower", 3, 1.00, 1.00),
    ("leader_follower", 4, 1.00, 1.00),
]


DEMO_ROBOTS = 3


def compile_demo(family: str, seed: int, folder: Path) -> Path:
    """Record one demo of ``family``, compile it, and return the task file."""
    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_demo

    video = record_demo(family, seed, DEMO_ROBOTS, folder / f"{family}.mp4")
    path = compile_video(video).save(folder / f"{family}.yaml")
    print(f"compiled {path} from {video.name}")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--workers", type=int, default=None)
    parser.add_argument("--task", action="append", default=[], type=Path)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--demo-seed", type=int, default=1)
    parser.add_argument("--examples", action="store_true", help="hand-written examples, no demo")
    args = parser.parse_args(argv)
    files = {family: ROOT / "examples" / f"{family}.yaml" for family, *_ in CASES}
    compiled_dir = None
    if not args.examples:
        compiled_dir = Path(tempfile.mkdtemp(prefix="lfdc_bench_"))
        for family in dict.fromkeys(f for f, *_ in CASES):
            files[family] = compile_demo(family, args.demo_seed, compiled_dir)
    for path in args.task:
        family = load_task(path).task.family
        if family not in files:
            parser.error(f"{path}: family {family!r} is not a behaviour task")
        files[family] = path
    rows = []
    for k, (family, robots, target, paper) in enumerate(CASES):
        task = load_task(files[family]).task
        # Distinct seed ranges per case, so no two cases share a scene layout.
        seed = args.seed + 1000 * k
        report = evaluate(task, trials=args.trials, seed=seed, robots=robots, workers=args.workers)
        failures = [
            {"scene_seed": t.scene_seed, "outcome": t.outcome, "reason": t.reason}
            for t in report.trials
            if t.outcome != "success"
        ]
        row = {
            "family": family,
            "source": "examples"
            if args.examples
            else f"compiled from a {DEMO_ROBOTS}-robot demo, seed {args.demo_seed}",
            "task_file": str(
                files[family].relative_to(ROOT)
                if files[family].is_relative_to(ROOT)
                else files[family].name
            ),
            "robots": robots,
            "trials": args.trials,
            "seed": seed,
            "successes": report.successes,
            "success_rate": round(report.success_rate, 4),
            "target": target,
            "met": report.success_rate >= target,
            "paper_success_rate": paper,
            "mean_sim_time_s": round(sum(t.sim_time_s for t in report.trials) / args.trials, 2),
            "wall_s": round(report.wall_s, 1),
            "failures": failures,
        }
        rows.append(row)
        print(
            f"{family:16s} {robots} robots: {report.successes}/{args.trials} "
            f"({report.success_rate:.1%}, target {target:.0%}) in {report.wall_s:.1f} s"
        )
        for f in failures:
            print(f"    seed {f['scene_seed']}: {f['reason']}")
    results = {
        **provenance(),
        "seed_derivation": f"case k uses seed = --seed + 1000 k; {SEED_DERIVATION}",
        "cases": rows,
    }
    if compiled_dir is not None:
        results["compiled_tasks"] = {
            f: load_task(p).task.model_dump(mode="json", exclude_defaults=True)
            for f, p in files.items()
        }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    return 0 if all(r["met"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
