"""Learned contact skills against the PD prior alone (writes bench/results/learn.json).

For each task (transport, rotate): record ``--demos`` demonstrations on seeds never used in
development, train the goal classifier C(I) from them once (when a reward reads it), learn
the skill with each of ``--rewards`` at the same ``--budget-min`` of wall clock (``full`` is
the method, ``ik`` and ``classifier`` the paper's Table II ablations, ``naive`` plain SAC on a
hand-made dense reward with no prior, demos or classifier), then run ``--trials`` randomised
trials from contact on held-out scenes with every learned policy and with the prior alone on
the same scenes, judged by the family's success check. Learning curves (train success rate
against env steps and minutes) go beside the JSON as CSV and PNG, one per task and reward.
Issue 18's targets: transport >= 90 %, rotate (180 +/- 2 deg) >= 85 %, within 30 minutes.

Run: ``python bench/bench_learn.py --budget-min 30``; two tasks at once as two processes
(``--tasks transport`` and ``--tasks rotate``) update the one JSON under a file lock. Each
result records its budget and the load average before and after. ``--store DIR`` also puts
each learned policy into a skill store (as ``lfdc learn`` would), for end-to-end runs
(``lfdc eval --skills DIR``, ``bench_sensing.py --skills DIR``); a rerun without ``--fresh``
resumes each run from its checkpoint, so storing what a finished run learned retrains nothing.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import machine_info, provenance, utc_now

from lfdc.dsl.taskfile import load_task
from lfdc.files import atomic_write_text
from lfdc.skills_lib.learned.config import LearnConfig, config_for_reward
from lfdc.skills_lib.learned.evaluate import evaluate, sb3_policy
from lfdc.skills_lib.learned.learn import CURVE_FILE, judging_env, make_env, train
from lfdc.skills_lib.learned.spec import ContactSpec, contact_spec, learn_entries

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "learn.json"
TASKS = {"transport": "examples/object_transport.yaml", "rotate": "examples/object_rotate.yaml"}
FAMILIES = {"transport": "object_transport", "rotate": "object_rotate"}
REWARDS = ("full", "naive", "ik", "classifier")  # the method and its baseline first
DEMO_SEED_BASE = 720_000  # demos never used in development (those were 700000+)
TRIAL_SEED_BASE = 900_000  # trial scenes never used in development or by the trainer


def record_demos(mode: str, count: int, folder: Path) -> Path:
    from lfdc.sim.demonstrators.record import record_demo

    folder.mkdir(parents=True, exist_ok=True)
    for i in range(count):
        out = folder / f"{FAMILIES[mode]}_{DEMO_SEED_BASE + i}.mp4"
        if not out.exists():
            record_demo(FAMILIES[mode], DEMO_SEED_BASE + i, None, out)
    return folder


def plot_curve(csv_path: Path, png_path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import csv

    import matplotlib.pyplot as plt

    rows = [r for r in csv.DictReader(csv_path.open()) if r["train_success_rate"]]
    if not rows:
        return
    rate = [float(r["train_success_rate"]) for r in rows]
    fig, (by_steps, by_minutes) = plt.subplots(1, 2, figsize=(9, 3.5), sharey=True)
    by_steps.plot([int(r["env_steps"]) for r in rows], rate)
    by_steps.set_xlabel("env steps")
    by_steps.set_ylabel("train success (last 20 episodes)")
    by_minutes.plot([float(r["wall_s"]) / 60 for r in rows], rate)
    by_minutes.set_xlabel("minutes of learning")
    by_steps.set_ylim(0, 1.05)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png_path, dpi=100)
    plt.close(fig)


def classifier(mode: str, demos: Path, work: Path, seed: int) -> tuple[Path, dict[str, Any]]:
    """C(I) trained once per task from the bench's demos (kept in ``work``)."""
    from lfdc.skills_lib.learned.goal_classifier import GoalClassifier
    from lfdc.skills_lib.learned.goal_training import train_goal_classifier

    folder = work / f"classifier_{mode}"
    t0 = time.perf_counter()
    if not (folder / "classifier.json").exists():
        task = load_task(ROOT / TASKS[mode]).task
        clf = train_goal_classifier(demos, task, seed=seed, compile_cache=work / "compiled")
        clf.save(folder)
    clf = GoalClassifier.load(folder)
    val = clf.metrics["validation"]
    summary = {
        "threshold": round(clf.threshold, 4),
        "validation": val,
        "demos": len(clf.metrics["demos"]),
        "validation_demos": len(clf.metrics["validation_demos"]),
        "demos_skipped": len(clf.metrics.get("demos_skipped", {})),
        "wall_s": round(time.perf_counter() - t0, 1),
    }
    return folder, summary


def learn_one(
    spec: ContactSpec,
    config: LearnConfig,
    run_dir: Path,
    demos: Path | None,
    scorer: Path | None,
    seeds: list[int],
    work: Path,
    store: Path | None = None,
) -> dict[str, Any]:
    """Train with ``config`` and play the trial scenes with the policy it keeps (stored
    into ``store`` when given)."""
    load_before = list(os.getloadavg())
    t0 = time.perf_counter()
    result = train(
        spec,
        config,
        run_dir,
        demos_dir=demos if config.demos else None,
        scorer_dir=scorer,
        compile_cache=work / "compiled",
    )
    train_s = time.perf_counter() - t0
    learned = evaluate(judging_env(spec, config), sb3_policy(result.model), seeds)
    stored = None
    if store is not None:
        from lfdc.skills_lib.learned.skill_folder import store_skill
        from lfdc.skills_lib.store import SkillStore

        name, _, version = spec.skill.partition("@")
        extra = {p.name: p for p in sorted(scorer.iterdir()) if p.is_file()} if scorer else {}
        stored = store_skill(result, SkillStore(store), name, int(version or 1), extra).ref
    return {
        "stored_as": stored,
        "config": config.to_json(),
        "demos": {"count": len(result.demos), "transitions": result.demo_transitions},
        "train": {
            "env_steps": result.env_steps,
            "wall_s": round(result.wall_s, 1),
            "episodes": result.episodes,
            "total_s_with_demos_and_selection": round(train_s, 1),
            "selected_at_env_steps": result.selected_at_steps,
            "screened_scenes": None if result.screened is None else result.screened.to_json(),
        },
        "learned": learned.to_json(),
        "failed_trials": [r["scene_seed"] for r in learned.per_trial if not r["success"]],
        "load_average_before": [round(v, 2) for v in load_before],
        "load_average_after": [round(v, 2) for v in os.getloadavg()],
    }


def bench_task(mode: str, args: argparse.Namespace, work: Path) -> None:
    task = load_task(ROOT / TASKS[mode]).task
    spec = contact_spec(task, learn_entries(task)[0])
    demos = record_demos(mode, args.demos, work / f"demos_{mode}")
    seeds = [TRIAL_SEED_BASE + i for i in range(args.trials)]
    prior_env = make_env(spec, config_for_reward("ik"))
    prior = evaluate(prior_env, None, seeds)
    head: dict[str, Any] = {
        **provenance(),
        "task_file": TASKS[mode],
        "budget_min": args.budget_min,
        "trial_seeds": [seeds[0], seeds[-1]],
        "demo_seeds_from": DEMO_SEED_BASE,
        "demos_recorded": args.demos,
        "prior_alone": prior.to_json(),
        "prior_failed_trials": [r["scene_seed"] for r in prior.per_trial if not r["success"]],
        "rewards": {},
    }
    scorer = None
    if any(r in ("full", "classifier") for r in args.rewards):
        scorer, head["goal_classifier"] = classifier(mode, demos, work, args.seed)
    save(mode, head, args.out)
    for reward in args.rewards:
        config = config_for_reward(
            reward, seed=args.seed, budget_s=args.budget_min * 60.0, **json.loads(args.config)
        )
        if reward == "naive":  # plain SAC: none of the method's aids
            config = replace(config, hard_scenes=0, actor_warmup_steps=0)
        run_dir = work / f"run_{mode}_{config.run_key()}"
        if args.fresh:
            shutil.rmtree(run_dir, ignore_errors=True)
        row = learn_one(
            spec, config, run_dir, demos, scorer if reward in ("full", "classifier") else None,
            seeds, work, args.store,
        )  # fmt: skip
        row["learned_beats_prior"] = row["learned"]["successes"] > prior.successes
        curve = args.out.with_name(f"{args.out.stem}_curve_{mode}_{reward}.csv")
        shutil.copyfile(run_dir / CURVE_FILE, curve)
        plot_curve(curve, curve.with_suffix(".png"), f"{mode}: --reward {reward}")
        row["curve_csv"] = curve.name
        row["measured_at"] = utc_now()
        head["rewards"][reward] = row
        save(mode, head, args.out)
        print(mode, reward, json.dumps({k: row[k] for k in ("train", "learned")}), flush=True)


def save(mode: str, row: dict[str, Any], out: Path) -> None:
    """Put ``row`` under ``mode`` in the JSON (earlier runs of it kept under "earlier"),
    read-modify-write under a lock: two benchmark processes share the file."""
    out.parent.mkdir(parents=True, exist_ok=True)
    with (out.parent / f".{out.name}.lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        results = json.loads(out.read_text()) if out.exists() else {}
        old = results.get(mode)
        if old is not None and old.get("started_at") != row.setdefault("started_at", utc_now()):
            results.setdefault("earlier", []).insert(0, {"task": mode, **old})
        row["machine"] = machine_info(load_average=list(os.getloadavg()))
        results[mode] = row
        atomic_write_text(out, json.dumps(results, indent=2) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", nargs="+", default=["transport", "rotate"], choices=list(TASKS))
    parser.add_argument("--rewards", nargs="+", default=list(REWARDS), choices=REWARDS)
    parser.add_argument("--budget-min", type=float, default=30.0)
    parser.add_argument("--demos", type=int, default=50)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--config", default="{}", help="LearnConfig overrides as JSON")
    parser.add_argument("--work", type=Path, default=Path("/tmp/lfdc_bench_learn"))
    parser.add_argument("--fresh", action="store_true", help="ignore a checkpoint of the same run")
    parser.add_argument("--out", type=Path, default=OUT, help="the JSON (smoke runs: elsewhere)")
    parser.add_argument("--store", type=Path, help="also store each learned skill here")
    args = parser.parse_args()
    for mode in args.tasks:
        bench_task(mode, args, args.work)


if __name__ == "__main__":
    main()
