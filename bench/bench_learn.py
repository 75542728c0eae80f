"""Learned contact skills against the PD prior alone (writes bench/results/learn.json).

For each task (transport, rotate): record ``--demos`` demonstrations on seeds never used in
development, learn the skill with ``--budget-min`` of wall clock (``--reward``), then run
``--trials`` randomised trials from contact on held-out scenes with the learned policy and
with the prior alone on the same scenes, judged by the family's success check. The learning
curve (train success rate against env steps and minutes) goes beside the JSON as CSV and PNG.
Issue 18's targets: transport >= 90 %, rotate (180 +/- 2 deg) >= 85 % after <= 30 minutes.

Run: ``python bench/bench_learn.py --budget-min 30`` (a short budget measures the pipeline,
not the targets; the JSON records which).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import machine_info, utc_now

from lfdc.dsl.taskfile import load_task
from lfdc.skills_lib.learned.config import config_for_reward
from lfdc.skills_lib.learned.evaluate import evaluate, sb3_policy
from lfdc.skills_lib.learned.learn import CURVE_FILE, make_env, train
from lfdc.skills_lib.learned.spec import contact_spec, learn_entries

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "learn.json"
TASKS = {"transport": "examples/object_transport.yaml", "rotate": "examples/object_rotate.yaml"}
FAMILIES = {"transport": "object_transport", "rotate": "object_rotate"}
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


def bench_task(mode: str, args: argparse.Namespace, work: Path) -> dict:
    task = load_task(ROOT / TASKS[mode]).task
    spec = contact_spec(task, learn_entries(task)[0])
    demos = record_demos(mode, args.demos, work / f"demos_{mode}") if args.demos else None
    config = config_for_reward(args.reward, seed=args.seed, budget_s=args.budget_min * 60.0)
    if args.action_repeat:
        config = replace(config, action_repeat=args.action_repeat)
    run_dir = work / f"run_{mode}_{config.run_key()}"
    if args.fresh:
        shutil.rmtree(run_dir, ignore_errors=True)
    t0 = time.perf_counter()
    result = train(spec, config, run_dir, demos_dir=demos)
    train_s = time.perf_counter() - t0
    seeds = [TRIAL_SEED_BASE + i for i in range(args.trials)]
    env = make_env(spec, config)
    learned = evaluate(env, sb3_policy(result.model), seeds)
    prior = evaluate(env, None, seeds) if config.prior else None
    curve_csv = OUT.with_name(f"learn_curve_{mode}.csv")
    shutil.copyfile(run_dir / CURVE_FILE, curve_csv)
    plot_curve(curve_csv, curve_csv.with_suffix(".png"), f"{mode}: --reward {args.reward}")
    return {
        "task_file": TASKS[mode],
        "reward": args.reward,
        "config": config.to_json(),
        "demos": {
            "count": len(result.demos),
            "seeds_from": DEMO_SEED_BASE,
            "transitions": result.demo_transitions,
        },
        "budget_min": args.budget_min,
        "train": {
            "env_steps": result.env_steps,
            "wall_s": round(result.wall_s, 1),
            "episodes": result.episodes,
            "total_s_with_demos_and_eval": round(train_s, 1),
        },
        "trial_seeds": [seeds[0], seeds[-1]],
        "learned": learned.to_json(),
        "prior_alone": None if prior is None else prior.to_json(),
        "learned_beats_prior": None if prior is None else learned.successes > prior.successes,
        "curve_csv": curve_csv.name,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--tasks", nargs="+", default=["transport", "rotate"], choices=list(TASKS))
    parser.add_argument("--budget-min", type=float, default=30.0)
    parser.add_argument("--reward", default="ik")
    parser.add_argument("--demos", type=int, default=50)
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--action-repeat", type=int, default=0)
    parser.add_argument("--work", type=Path, default=Path("/tmp/lfdc_bench_learn"))
    parser.add_argument("--fresh", action="store_true", help="ignore a checkpoint of the same run")
    parser.add_argument("--replot", action="store_true", help="only redraw the PNGs from the CSVs")
    args = parser.parse_args()
    if args.replot:
        for mode in args.tasks:
            curve = OUT.with_name(f"learn_curve_{mode}.csv")
            reward = json.loads(OUT.read_text())[mode]["reward"]
            plot_curve(curve, curve.with_suffix(".png"), f"{mode}: --reward {reward}")
        return
    results = json.loads(OUT.read_text()) if OUT.exists() else {}
    for mode in args.tasks:
        if mode in results:  # earlier runs stay, newest first after the current one
            results.setdefault("earlier", []).insert(0, {"task": mode, **results[mode]})
        results[mode] = bench_task(mode, args, args.work)
        results[mode]["measured_at"] = utc_now()
        results[mode]["machine"] = machine_info(load_average=list(os.getloadavg()))
        OUT.parent.mkdir(parents=True, exist_ok=True)
        OUT.write_text(json.dumps(results, indent=2) + "\n")
        print(mode, json.dumps({k: results[mode][k] for k in ("train", "learned", "prior_alone")}))


if __name__ == "__main__":
    main()
