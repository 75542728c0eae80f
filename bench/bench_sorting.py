"""Colour sorting from a stored transport skill, with no training: 30 randomised trials
(writes bench/results/sorting.json).

Issue 20's target: at least 90 % of 30 trials sort all four objects (other colour orders,
positions and zone places than the demo), the task compiled from a colour-sorting demo never
used in development, and the skill store byte-identical before and after (nothing trained).

Steps: hash the store; record the demo (``--demo-seed``) and compile it against the store
(``lfdc compile --skills``); if the compiled task still lists a skill to learn, no stored
skill fits its pushes and the trials are not run (the results say which and why); else run
the trials (``lfdc eval``'s randomised scenes, ``--seed`` + i, ``--sensing``, camera by
default). ``--task FILE`` also runs a given task file (e.g. examples/colour_sorting.yaml,
two pushers per object) on the same trial scenes. Hash the store again.

Without ``--skills`` the one-robot transport skill is learned first, into a fresh store
beside the results, as a user would: ``--learn-demos`` colour-sorting demos recorded from
seed ``--learn-seed`` on, the first compiled into the task to learn from, then ``lfdc
learn`` (``--reward``, ``--budget-min``). The results record the skill, its learning
settings and metrics.

Run: ``python bench/bench_sorting.py [--skills DIR] [--task FILE] [--trials 30]``
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import provenance

from lfdc.dsl.checks import resolve_skill
from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.taskfile import load_task
from lfdc.files import tree_sha256
from lfdc.runtime.evaluate import SEED_DERIVATION, evaluate
from lfdc.skills_lib.registry import SkillRegistry
from lfdc.skills_lib.store import SkillStore, registry_with_store

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "sorting.json"
TARGET = 0.90  # issue 20; the paper reports 88 % (Table II) and 77 % (its text)
# Colour-sorting demo seeds used while developing: 0-11 (tests), 61000-61019, 62000-62039,
# 63000-63079 (bench_demonstrators), 64000, 65000 (the runtime's sorting work, with trial
# scenes 65100-65129, 300000+, 310000+ and 320000+).
DEMO_SEED = 67000
TRIAL_SEED = 67100
LEARN_SEED = 66000  # the learning demos: 66000 on


def learned_transport_store(root: Path, args: argparse.Namespace) -> SkillStore:
    """A fresh store with the one-robot transport learned from colour-sorting demos."""
    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_successful_demos
    from lfdc.skills_lib.learned.learn_task import learn_task

    demos = root / "demos"
    videos = record_successful_demos(
        "colour_sorting", args.learn_demos, args.learn_seed, None, demos
    )
    store = SkillStore(root / "store", shipped=False)
    result = compile_video(videos[0], registry=registry_with_store(store))
    task_path = root / "colour_sorting.yaml"
    result.save(task_path)
    overrides = {"n_envs": 1, "vec": "dummy"}
    records = learn_task(
        task_path, demos, store, reward=args.reward, budget_s=60.0 * args.budget_min,
        seed=0, overrides=overrides,
    )  # fmt: skip
    for r in records:
        print(f"learned {r.ref}: {r.result.metrics()}")
    return store


def skill_summary(store: SkillStore, ref: str) -> dict[str, object]:
    """What the results say about a stored skill the trials ran."""
    skill = store.get(ref)
    signature = skill.manifest.signature
    return {
        "description": skill.manifest.description,
        "robots": [signature.robots_min, signature.robots_max],
        "learned_from": [d.model_dump(mode="json") for d in skill.manifest.demos][:3],
        "demos": len(skill.manifest.demos),
        "learn_config": skill.manifest.details.get("learn_config"),
        "metrics": skill.manifest.metrics,
    }


def compile_demo(seed: int, folder: Path, registry: SkillRegistry) -> TaskGraph:
    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_demo

    video = record_demo("colour_sorting", seed, None, folder / "colour_sorting.mp4")
    result = compile_video(video, registry=registry)
    result.save(folder / "colour_sorting.yaml")
    return result.task


def run_case(
    name: str, task: TaskGraph, registry: SkillRegistry, args: argparse.Namespace
) -> dict[str, object]:
    """The trials of one task file, or why they cannot run without training."""
    skills = sorted({s.skill for s in task.segments if s.label == "transport"})
    resolved = sorted({str(resolve_skill(s, registry)) for s in skills})
    row: dict[str, object] = {"task": name, "transport_skills": skills, "resolved": resolved}
    roles = {r.id: (r.robots.min, r.robots.max) for r in task.entities.roles}
    row["roles"] = roles
    to_learn = [e.skill for e in task.learn if resolve_skill(e.skill, registry) is None]
    if to_learn:
        row.update(
            ran=False,
            reason="the task lists skills to learn ("
            + ", ".join(to_learn)
            + "): no stored transport skill takes its pushes (roles "
            + ", ".join(f"{r} {lo}-{hi} robots" for r, (lo, hi) in roles.items())
            + "), and running it would need training",
        )
        print(f"{name}: not run: {row['reason']}")
        return row
    report = evaluate(
        task, trials=args.trials, seed=args.seed, workers=args.workers, registry=registry,
        sensing=args.sensing,
    )  # fmt: skip
    failures = [
        {"scene_seed": t.scene_seed, "outcome": t.outcome, "reason": t.reason}
        for t in report.trials
        if t.outcome != "success"
    ]
    row.update(
        ran=True,
        trials=args.trials,
        seed=args.seed,
        sensing=args.sensing,
        successes=report.successes,
        success_rate=round(report.success_rate, 4),
        target=TARGET,
        met=report.success_rate >= TARGET,
        mean_sim_time_s=round(sum(t.sim_time_s for t in report.trials) / args.trials, 2),
        wall_s=round(report.wall_s, 1),
        failures=failures,
    )
    print(
        f"{name}: {report.successes}/{args.trials} ({report.success_rate:.1%}) in {report.wall_s:.0f} s"
    )
    for f in failures:
        print(f"    seed {f['scene_seed']}: {f['reason']}")
    return row


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skills", type=Path, default=None, help="store with a transport skill")
    parser.add_argument("--task", type=Path, action="append", default=[])
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=TRIAL_SEED)
    parser.add_argument("--demo-seed", type=int, default=DEMO_SEED)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--sensing", default="camera", choices=["camera", "state"])
    parser.add_argument("--learn-demos", type=int, default=50)
    parser.add_argument("--learn-seed", type=int, default=LEARN_SEED)
    parser.add_argument("--reward", default="ik")
    parser.add_argument("--budget-min", type=float, default=11.0)
    parser.add_argument("--out", type=Path, default=OUT)
    args = parser.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="lfdc_sorting_"))
    started = time.perf_counter()
    store = SkillStore(args.skills) if args.skills else learned_transport_store(work, args)
    before = tree_sha256(store.root)
    registry = registry_with_store(store)
    cases = [run_case(f"compiled from colour-sorting demo seed {args.demo_seed}",
                      compile_demo(args.demo_seed, work, registry), registry, args)]  # fmt: skip
    for path in args.task:
        cases.append(run_case(str(path), load_task(path).task, registry, args))
    after = tree_sha256(store.root)
    results = {
        **provenance(),
        "seed_derivation": SEED_DERIVATION,
        "store": "--skills " + str(args.skills) if args.skills else "fresh, learned by this run",
        "transport_skills": {
            ref: skill_summary(store, ref)
            for ref in sorted({r for c in cases for r in c["resolved"] if r != "None"})
        },
        "store_sha256_before": before,
        "store_sha256_after": after,
        "store_unchanged": before == after,
        "cases": cases,
        "wall_s": round(time.perf_counter() - started, 1),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2, default=str) + "\n")
    print(f"store unchanged: {before == after}; wrote {args.out}")
    return 0 if before == after and all(c.get("met") for c in cases) else 1


if __name__ == "__main__":
    raise SystemExit(main())
