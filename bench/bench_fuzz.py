"""The fuzz suite at length: thousands of generated bad inputs through every reading command.

Issue 22's targets: 0 tracebacks, 0 hangs (every case under 5 s), 0 inputs changed, 0
outputs left after an error, 0 invalid inputs accepted (targeted classes; a random mutation
may stay valid and is judged only on its handling), over at least 2,000 generated bad inputs.
The makers are the CI suite's (``tests/fuzz``), seeded here; skill folders and archives
included (a real learned skill, damaged). Writes ``bench/results/fuzz.json``.
Run: ``python bench/bench_fuzz.py [--scale 1.0] [--seed 2026]``.
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.machine import write_results  # noqa: E402
from tests.fuzz import other_cases, skill_cases, task_cases  # noqa: E402
from tests.fuzz.judge import CASE_LIMIT_S, Case, Outcome, run_case  # noqa: E402

RESULTS = Path(__file__).with_name("results") / "fuzz.json"
# Generated inputs per maker at scale 1 (a file, a video or a command line each).
PER_SANITY_CLASS = 60
PER_BOMB = 25
MUTANTS = 600
PER_SCENE_CLASS = 20
SCENE_MUTANTS = 100
PER_VIDEO_CLASS = 10
PER_PROFILE_CLASS = 10
SEEDS = 40
# Each damaged store goes through 8 commands, each archive through 4 imports.
PER_SKILL_FOLDER_CLASS = 8
PER_ARCHIVE_CLASS = 10
MIN_INPUTS = 2_000


def _count(n: float, scale: float) -> int:
    return max(1, round(n * scale))


def generate_and_run(folder: Path, rng: random.Random, scale: float) -> tuple[list[Outcome], int]:
    """Every maker's cases, run as they are made; returns the outcomes and the input count."""
    outcomes: list[Outcome] = []
    inputs = 0

    def run(cases: list[Case]) -> list[Outcome]:
        done = [run_case(c, CASE_LIMIT_S) for c in cases]
        outcomes.extend(done)
        return done

    task = folder / "task.yaml"
    task.write_text(task_cases.BASE_TASK)
    scene = folder / "scene.yaml"
    base_scene = other_cases.base_scene_text()
    scene.write_text(base_scene)
    video = other_cases.make_base_video(folder)
    for name in sorted(task_cases.SANITY_BREAKS):
        for _ in range(_count(PER_SANITY_CLASS, scale)):
            run(task_cases.sanity_case(rng, folder, name))
            inputs += 1
    for name in sorted(task_cases.YAML_BOMBS):
        for _ in range(_count(PER_BOMB, scale)):
            run(task_cases.bomb_case(rng, folder, name))
            inputs += 1
    (folder / "special").mkdir()
    special = task_cases.special_input_cases(folder / "special")
    run(special)
    inputs += len(special) // 4
    for i in range(_count(MUTANTS, scale)):
        path, cases = task_cases.mutant_cases(rng, folder, i % 50)
        first = run(cases)
        if first[0].exit_code == 1:
            run(task_cases.follow_up(path, folder))
        inputs += 1
    for name in other_cases.SCENE_BREAKS:
        for _ in range(_count(PER_SCENE_CLASS, scale)):
            run(other_cases.scene_case(rng, folder, base_scene, name))
            inputs += 1
    for i in range(_count(SCENE_MUTANTS, scale)):
        run(other_cases.scene_mutant(rng, folder, base_scene, i % 50))
        inputs += 1
    for name in other_cases.VIDEO_BREAKS:
        for _ in range(_count(PER_VIDEO_CLASS, scale)):
            run(other_cases.video_case(rng, folder, video, name))
            inputs += 1
    for name in other_cases.PROFILE_BREAKS:
        for _ in range(_count(PER_PROFILE_CLASS, scale)):
            run(other_cases.profile_case(rng, folder, video, name))
            inputs += 1
    inputs += _skill_cases(folder, video, rng, scale, run)
    usage = other_cases.usage_cases(folder, task, scene)
    outputs = other_cases.output_cases(folder, task, scene, video)
    seeds = other_cases.seed_cases(rng, folder, task, _count(SEEDS, scale))
    for cases in (usage, outputs, seeds):
        run(cases)
        inputs += len(cases)
    return outcomes, inputs


def _skill_cases(folder: Path, video: Path, rng: random.Random, scale: float, run: Any) -> int:
    """Damaged copies of a real stored skill and hostile archives; returns the input count."""
    (folder / "skills").mkdir()
    base = skill_cases.make_base_store(folder / "skills")
    inputs = 0
    for name in sorted(skill_cases.FOLDER_BREAKS):
        for _ in range(_count(PER_SKILL_FOLDER_CLASS, scale)):
            run(skill_cases.folder_case(rng, folder, base, video, name))
            inputs += 1
    for name in skill_cases.ARCHIVE_BREAKS:
        for _ in range(_count(PER_ARCHIVE_CLASS, scale)):
            run(skill_cases.archive_case(rng, folder, base, name))
            inputs += 1
    return inputs


def summarise(outcomes: list[Outcome], inputs: int, wall_s: float, scale: float) -> dict[str, Any]:
    by_command: Counter[str] = Counter(o.case.command for o in outcomes)
    by_class: Counter[str] = Counter(o.case.kind.split(":")[0] for o in outcomes)
    exits: dict[str, Counter[int]] = defaultdict(Counter)
    for o in outcomes:
        exits[o.case.kind.split(":")[0]][o.exit_code] += 1
    failures = [o for o in outcomes if not o.ok]
    mutants = [o for o in outcomes if o.case.kind == "task:mutant" and o.case.argv[0] == "validate"]
    counts = {
        "tracebacks": sum(1 for o in outcomes if o.traceback),
        "hangs": sum(1 for o in outcomes if o.hung),
        "inputs_changed": sum(1 for o in outcomes if o.inputs_changed),
        "outputs_left_after_error": sum(1 for o in outcomes if o.outputs_left),
        "multi_line_messages": sum(1 for o in outcomes if o.multi_line_message),
        "invalid_accepted": sum(1 for o in outcomes if o.accepted_invalid),
        "wrong_exit_code": sum(1 for o in outcomes if o.wrong_exit),
    }
    seconds = sorted(o.seconds for o in outcomes)
    return {
        "benchmark": "fuzz",
        "scale": scale,
        "generated_inputs": inputs,
        "command_runs": len(outcomes),
        "wall_s": round(wall_s, 1),
        "case_limit_s": CASE_LIMIT_S,
        "slowest_case_s": round(seconds[-1], 3),
        "median_case_s": round(seconds[len(seconds) // 2], 4),
        "counts": counts,
        "targets_met": all(v == 0 for v in counts.values()) and inputs >= MIN_INPUTS,
        "runs_by_command": dict(sorted(by_command.items())),
        "runs_by_class": dict(sorted(by_class.items())),
        "exit_codes_by_class": {k: dict(sorted(v.items())) for k, v in sorted(exits.items())},
        "random_task_mutants_valid": sum(1 for o in mutants if o.exit_code == 0),
        "random_task_mutants": len(mutants),
        "skill_inputs": {
            "damaged_folders": sum(1 for o in outcomes if o.case.kind.startswith("skill:"))
            // len(skill_cases.store_commands("", Path("s"), Path("f"), Path("v"))),
            "hostile_archives": sum(1 for o in outcomes if o.case.kind.startswith("archive:")) // 4,
        },
        "failures": [o.describe()[:2000] for o in failures[:20]],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", type=float, default=1.0, help="cases per maker x this")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args()
    start = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="lfdc-fuzz-") as tmp:
        outcomes, inputs = generate_and_run(Path(tmp), random.Random(args.seed), args.scale)
    report = summarise(outcomes, inputs, time.perf_counter() - start, args.scale)
    report["seed"] = args.seed
    write_results(args.out, report)
    print(json.dumps({k: report[k] for k in ("generated_inputs", "command_runs", "wall_s",
                                             "counts", "targets_met")}, indent=2))  # fmt: skip
    return 0 if report["targets_met"] else 1


if __name__ == "__main__":
    sys.exit(main())
