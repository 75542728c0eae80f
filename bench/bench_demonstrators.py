"""How often each scripted demonstrator succeeds, on seeds never used while developing it
(writes bench/results/demonstrators.json).

A demonstration that fails cannot be compiled into a task file, so issue 20 asks the
colour-sorting demonstrator to succeed on at least 95 % of seeds. Each seed runs
:func:`lfdc.sim.demonstrators.record.run_demo` (physics and teleoperator, no camera) on the
family's scene for that seed; a failure records how far the run got (simulated time, the
objects still out of place when it stopped).

Seeds 61000-61019 and 62000-62039 were used while developing the colour-sorting
demonstrator; the default range starts at 63000.

Run: ``python bench/bench_demonstrators.py [--family colour_sorting] [--first-seed 63000]
[--seeds 80]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import provenance

from lfdc.sim.demonstrators.record import run_demo
from lfdc.sim.generate import generate_scene

OUT = Path(__file__).parent / "results" / "demonstrators.json"
TARGETS = {"colour_sorting": 0.95}  # issue 20
DEVELOPMENT_SEEDS = {"colour_sorting": ["61000-61019", "62000-62039"]}


def run_family(family: str, first_seed: int, seeds: int) -> dict[str, object]:
    """Run the demonstrator of ``family`` on ``seeds`` consecutive seeds."""
    start = time.perf_counter()
    failures = []
    for seed in range(first_seed, first_seed + seeds):
        run = run_demo(generate_scene(family, seed), seed)
        if run.success:
            continue
        demo = run.demonstrator
        out = [o.id for o in getattr(demo, "items", []) if not demo.in_zone(o.id)]  # type: ignore[attr-defined]
        failures.append(
            {"seed": seed, "sim_time_s": round(run.world.time_s, 1), "objects_out_of_place": out}
        )
        print(f"    seed {seed}: failed after {run.world.time_s:.1f} s, out of place: {out}")
    successes = seeds - len(failures)
    target = TARGETS.get(family)
    return {
        "family": family,
        "seeds": f"{first_seed}-{first_seed + seeds - 1}",
        "development_seeds_not_used": DEVELOPMENT_SEEDS.get(family, []),
        "runs": seeds,
        "successes": successes,
        "success_rate": round(successes / seeds, 4),
        "target": target,
        "met": None if target is None else successes / seeds >= target,
        "wall_s": round(time.perf_counter() - start, 1),
        "failures": failures,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--family", action="append", default=[])
    parser.add_argument("--first-seed", type=int, default=63000)
    parser.add_argument("--seeds", type=int, default=80)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    rows = []
    for family in args.family or ["colour_sorting"]:
        row = run_family(family, args.first_seed, args.seeds)
        print(
            f"{family}: {row['successes']}/{row['runs']} ({row['success_rate']:.1%}) "
            f"on seeds {row['seeds']} in {row['wall_s']} s"
        )
        rows.append(row)
    results = {**provenance(), "families": rows}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    return 0 if all(r["met"] is not False for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
