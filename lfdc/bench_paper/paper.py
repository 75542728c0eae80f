"""``lfdc bench paper``: every row of the paper's Tables I and II, method against baseline.

Per row: the family's demonstration is recorded (behaviour tasks with 3 robots, contact
tasks with the family's own) and compiled by ``lfdc compile``'s pipeline, and the method is
evaluated on randomised scenes, the baseline on the very same scenes. Behaviour rows and
colour sorting: the fair naive-SAC baseline of ``baseline_fair`` (three training seeds,
centralised control of every robot). Contact rows (``learning``): the skill learned with
each reward of Table II, the naive reward being the baseline. Colour sorting runs a
one-robot transport skill, learned once from its demos (its pushes are one robot's each,
the contact rows' two pushers'). A part
that cannot run keeps its row with ``status: cannot run yet`` and the reason, so the
tables always have every row. Every part is kept in ``OUT/parts`` as it ends
(:mod:`lfdc.bench_paper.parts`), and ``resume`` takes those made with the same settings.
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from lfdc.bench_paper.baseline_fair import (
    FULL_BUDGET,
    QUICK_BUDGET,
    TRAIN_SEEDS,
    FairBudget,
    summarise,
    train_and_eval,
)
from lfdc.bench_paper.learning import FULL_LEARN, QUICK_LEARN, LearnBudget, registry_for
from lfdc.bench_paper.parts import CANNOT_RUN, PARTS_DIR, PartStore
from lfdc.bench_paper.provenance import provenance
from lfdc.bench_paper.tables import (
    DEMO_ROBOTS,
    ROW_SEED_STRIDE,
    TABLE_I,
    TABLE_II,
    TableRow,
)
from lfdc.runtime.backend import Backend, StartMethod, run_jobs

if TYPE_CHECKING:
    from lfdc.skills_lib.registry import SkillRegistry

Sensing = Literal["camera", "state"]
RESULTS_FORMAT = "lfdc-bench-paper/1"
# Who perceives through ``--sensing``: the trials run as lfdc eval runs them; the naive-SAC
# baselines of the behaviour rows and sorting are SB3 policies on the simulator's state.
SENSING_NOTE = (
    "the method's trials and the contact rows' skills run through lfdc eval with it; the "
    "behaviour and sorting baselines act on the simulator's state"
)
# --quick: trials per row (the full run's default is the paper's 30).
QUICK_TRIALS = 4
# The paper's trials per row.
FULL_TRIALS = 30
BEHAVIOUR_FAMILIES: tuple[str, ...] = tuple(
    dict.fromkeys(r.family for r in TABLE_I if r.needs is None)
)
LEARN_SEED = 0  # SAC, training scenes and classifier (lfdc learn's default)
# Colour sorting's one-robot transport learns with the keypoint reward: the goal classifier
# C(I) is trained for object_pose goals, not yet for zone_by_attribute ones.
SORTING_REWARD = "ik"


@dataclass(frozen=True)
class PaperConfig:
    """What ``lfdc bench paper`` runs: trials, budgets, seeds, sensing, where to write."""

    out: Path
    trials: int = FULL_TRIALS
    quick: bool = False
    sensing: Sensing = "camera"  # as lfdc eval: what the paper's robots had
    seed: int = 1000
    demo_seed: int = 1
    workers: int = 2
    ray_address: str | None = None  # None: the local pool; "auto" or host:port: Ray
    resume: bool = False  # take finished parts from out/parts made with these settings

    @property
    def budget(self) -> FairBudget:
        """Each behaviour-row baseline training's."""
        return QUICK_BUDGET if self.quick else FULL_BUDGET

    @property
    def baseline_seeds(self) -> tuple[int, ...]:
        """The naive-SAC baseline's training seeds (--quick: the first only)."""
        return TRAIN_SEEDS[:1] if self.quick else TRAIN_SEEDS

    @property
    def learn(self) -> LearnBudget:
        """Each contact skill's, whatever its reward."""
        return QUICK_LEARN if self.quick else FULL_LEARN

    def backend(self, start_method: StartMethod | None = None) -> Backend:
        """Where the rows' trials and trainings run."""
        return Backend(self.ray_address, self.workers, start_method=start_method)

    def settings(self) -> dict[str, Any]:
        """What every part's result depends on (where it ran aside): a kept part with other
        settings is run again."""
        return {
            "trials": self.trials,
            "quick": self.quick,
            "sensing": self.sensing,
            "seed": self.seed,
            "demo_seed": self.demo_seed,
            "baseline_budget": self.budget.to_json(),
            "baseline_seeds": list(self.baseline_seeds),
            "learn": {**self.learn.to_json(), "seed": LEARN_SEED},
        }

    @property
    def skills_dir(self) -> Path:
        """The store the run's contact skills are learned into."""
        return self.out / "skills"

    def training_seeds(self, part: str) -> tuple[int, ...]:
        """The seeds a contact row's ``part`` is learned with: the baseline's, else one."""
        return self.baseline_seeds if part == "baseline" else (LEARN_SEED,)

    def parts(self, made: dict[str, Any]) -> PartStore:
        """The run's finished parts; new ones are tagged with ``made``."""
        return PartStore(self.out / PARTS_DIR, self.settings(), made, self.resume)


def method_part(row: TableRow) -> str:
    """The part holding a row's method trials (for colour sorting, its learning too)."""
    return f"{row.key}-method"


def training_part(row: TableRow, part: str, seed: int) -> str:
    """The part of one training of a row: a reward's skill, or a baseline seed."""
    return f"{row.key}-{part}-seed{seed}"


@dataclass(frozen=True)
class PlannedPart:
    """One part of a full run and the wall clock its training may take (0: trials only)."""

    name: str
    training_s: float
    parallel: bool = False  # trained beside others, ``workers`` at a time (the baselines)


def planned_parts(cfg: PaperConfig) -> list[PlannedPart]:
    """Every part :func:`run_paper` keeps, in the order it runs them."""
    from lfdc.bench_paper.learning import REWARD_OF_PART

    planned = []
    for row in TABLE_I:
        if row.needs == "learn":
            for part in REWARD_OF_PART:
                planned += [
                    PlannedPart(training_part(row, part, s), cfg.learn.budget_s)
                    for s in cfg.training_seeds(part)
                ]
        else:  # colour sorting learns its one-robot push inside its method part
            learns = row.needs == "transport_skill"
            planned.append(PlannedPart(method_part(row), cfg.learn.budget_s if learns else 0.0))
    for row in TABLE_I:
        if row.needs != "learn":
            planned += [
                PlannedPart(training_part(row, "baseline", s), cfg.budget.wall_budget_s, True)
                for s in TRAIN_SEEDS
            ]
    return planned


def _cannot(reason: str) -> dict[str, Any]:
    return {"status": CANNOT_RUN, "reason": reason, "success_rate": None}


def _compile_demo(
    family: str, cfg: PaperConfig, folder: Path, registry: SkillRegistry | None = None
) -> tuple[Path, str]:
    """Record ``family``'s demo (the first that succeeds from ``demo_seed`` on, as ``lfdc demo
    record --count 1``) and compile it, against ``registry``'s skills, into ``out/tasks``;
    behaviour demos have DEMO_ROBOTS robots, contact demos the family's own."""
    from lfdc.compiler.compile import compile_video
    from lfdc.sim.demonstrators.record import record_successful_demos

    robots = DEMO_ROBOTS if family in BEHAVIOUR_FAMILIES else None
    [video] = record_successful_demos(family, 1, cfg.demo_seed, robots, folder)
    tasks = cfg.out / "tasks"
    tasks.mkdir(parents=True, exist_ok=True)
    return compile_video(video, registry=registry).save(tasks / f"{family}.yaml"), video.name


def _ran(report: Any) -> dict[str, Any]:
    return {
        "status": "ran",
        "success_rate": round(report.success_rate, 4),
        "successes": report.successes,
        "wall_s": round(report.wall_s, 2),
        "trials": [t.to_json() for t in report.trials],
    }


def _evaluator(
    row: TableRow, seed: int, cfg: PaperConfig
) -> Callable[[Path, SkillRegistry | None], dict[str, Any]]:
    """Runs a task file on the row's scenes, as ``lfdc eval`` does."""

    def evaluate_task(task_file: Path, registry: SkillRegistry | None = None) -> dict[str, Any]:
        from lfdc.dsl.taskfile import load_task
        from lfdc.runtime.evaluate import evaluate

        task = load_task(task_file).task
        report = evaluate(
            task,
            trials=cfg.trials,
            seed=seed,
            robots=row.robots,
            backend=cfg.backend(),
            registry=registry,
            sensing=cfg.sensing,
        )
        return _ran(report)

    return evaluate_task


def _contact_parts(
    row: TableRow,
    task_file: Path,
    seed: int,
    cfg: PaperConfig,
    parts_kept: PartStore,
    log: Callable[[str], None],
) -> dict[str, dict[str, Any]]:
    """The row's skill learned with each reward of REWARD_OF_PART, each then evaluated; the
    baseline (naive reward) with every training seed of the behaviour rows' baseline."""
    from lfdc.bench_paper.learning import REWARD_OF_PART, learn_part, record_extra_demos

    demos = record_extra_demos(row.family, cfg.learn.demos, cfg.out / "demos" / row.family)
    evaluate_task = _evaluator(row, seed, cfg)
    parts = {}
    skills = cfg.skills_dir
    for part, reward in REWARD_OF_PART.items():
        seeds = cfg.training_seeds(part)
        learn = partial(learn_part, task_file, reward, demos, skills, cfg.learn)
        runs = [
            parts_kept.run(training_part(row, part, s), partial(learn, s, evaluate_task), log)
            for s in seeds
        ]
        failed = [r for r in runs if r.get("status") != "ran"]
        if part != "baseline":
            parts[part] = runs[0]
        elif failed:
            parts[part] = failed[0]
        else:
            parts[part] = summarise(
                [{**r, "train_seed": s} for r, s in zip(runs, seeds, strict=True)]
            )
        log(f"{row.label}: {part} ({reward} reward) {_rate(parts[part])}")
    return parts


def _rate(part: dict[str, Any]) -> str:
    if part.get("status") != "ran":
        return f"cannot run: {part.get('reason', '')}"
    return f"{part['success_rate']:.0%}"


def _sorting(
    row: TableRow, seed: int, cfg: PaperConfig, folder: Path, log: Callable[[str], None]
) -> dict[str, Any]:
    """Colour sorting from its demo compiled against the run's store. Its pushes are one
    robot's each, so no transport skill of the contact rows (two pushers) fits them: the
    one-robot transport the compiled task lists is learned once, from the family's extra
    demos as ``lfdc learn`` would (reward SORTING_REWARD), then every trial runs it."""
    from lfdc.bench_paper.learning import learn_part, record_extra_demos
    from lfdc.dsl.taskfile import load_task

    skills = cfg.skills_dir
    registry = registry_for(skills) if skills.is_dir() else None
    task_file, video = _compile_demo(row.family, cfg, folder, registry)
    task = load_task(task_file).task
    made = {"task_file": str(task_file.relative_to(cfg.out)), "demo_video": video}
    evaluate_task = _evaluator(row, seed, cfg)
    if not task.learn:
        return {**evaluate_task(task_file, registry), **made}
    demos = record_extra_demos(row.family, cfg.learn.demos, cfg.out / "demos" / row.family)
    part = learn_part(
        task_file, SORTING_REWARD, demos, skills, cfg.learn, LEARN_SEED, evaluate_task
    )
    log(f"{row.label}: learned {', '.join(e.skill for e in task.learn)} ({SORTING_REWARD} reward)")
    return {**part, **made}


def _baselines(
    rows: list[tuple[TableRow, int]],
    cfg: PaperConfig,
    parts_kept: PartStore,
    log: Callable[[str], None],
) -> dict[str, dict]:
    """The naive-SAC baseline of every row that learns no contact skill (the behaviour rows,
    colour sorting), three seeds each, two trainings at once (one a core); each training is
    kept as it ends. A row runs with its robots, else its family's default (as its method)."""
    from lfdc.sim.families import FAMILIES

    def robots(row: TableRow) -> int:
        return row.robots or FAMILIES.get(row.family).default_robots

    jobs = [(row, seed, s) for row, seed in rows for s in TRAIN_SEEDS]
    names = [training_part(row, "baseline", s) for row, _, s in jobs]
    runs: dict[int, dict[str, Any]] = {}
    for i, name in enumerate(names):
        if (kept := parts_kept.take(name, log)) is not None:
            runs[i] = kept
    todo = [i for i in range(len(jobs)) if i not in runs]

    def keep(k: int, result: dict[str, Any]) -> None:
        runs[todo[k]] = parts_kept.put(names[todo[k]], result)
        log(f"{names[todo[k]]}: {result['success_rate']:.0%}")

    # spawn: fresh interpreters, so torch's thread pools are not inherited mid-state. The
    # models are not kept (each lives in a temporary folder where it trained): the results
    # hold what they did, and the repo stays lean.
    if todo:
        run_jobs(
            train_and_eval,
            [
                (row.family, robots(row), s, seed, cfg.trials, cfg.budget)
                for row, seed, s in (jobs[i] for i in todo)
            ],
            backend=cfg.backend(start_method="spawn"),
            on_result=keep,
        )
    out: dict[str, dict] = {}
    for row, _seed in rows:
        mine = [runs[i] for i, (j_row, _, _) in enumerate(jobs) if j_row is row]
        out[row.key] = summarise(mine)
    return out


def run_paper(cfg: PaperConfig, log: Callable[[str], None] = print) -> dict[str, Any]:
    """Run every row and return the results document (the caller writes it)."""
    from lfdc.bench_paper.replay import record_replay

    t0 = time.perf_counter()
    made = provenance()  # before any work: the commit and tree the run starts from
    parts_kept = cfg.parts({"commit": made["commit"], "machine": made["machine"]})
    seeds = {row.key: cfg.seed + ROW_SEED_STRIDE * k for k, row in enumerate(TABLE_I)}
    rows: list[dict[str, Any]] = []
    table_ii: dict[str, dict[str, Any]] = {}
    compiled: dict[str, tuple[Path, str]] = {}
    with tempfile.TemporaryDirectory(prefix="lfdc_bench_demo_") as tmp:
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
            if row.needs == "transport_skill":
                entry["method"] = parts_kept.run(
                    method_part(row),
                    partial(_sorting, row, seeds[row.key], cfg, Path(tmp), log),
                    log,
                )
                rows.append(entry)  # its baseline trains with the behaviour rows'
                continue
            if row.family not in compiled:
                compiled[row.family] = _compile_demo(row.family, cfg, Path(tmp))
                log(f"compiled {row.family} from {compiled[row.family][1]}")
            task_file, entry["demo_video"] = compiled[row.family]
            entry["task_file"] = str(task_file.relative_to(cfg.out))
            if row.needs == "learn":
                parts = _contact_parts(row, task_file, seeds[row.key], cfg, parts_kept, log)
                entry["method"], entry["baseline"] = parts["method"], parts["baseline"]
                paper = TABLE_II[row.family]
                table_ii[row.family] = {
                    name: {**parts["method" if name == "full" else name], "paper_success_rate": p}
                    for name, p in paper.items()
                }
            else:
                entry["method"] = parts_kept.run(
                    method_part(row),
                    partial(_evaluator(row, seeds[row.key], cfg), task_file),
                    log,
                )
            log(f"{row.label}: method {_rate(entry['method'])}")
            rows.append(entry)
    trained = [(r, seeds[r.key]) for r in TABLE_I if r.needs != "learn"]
    for key, result in _baselines(trained, cfg, parts_kept, log).items():
        entry = next(e for e in rows if e["key"] == key)
        entry["baseline"] = result
        log(f"{entry['label']}: baseline {result['success_rate']:.0%} (3 seeds)")
    videos = {}
    for family, (task_file, _) in compiled.items():
        first = next(e for e in rows if e["family"] == family)
        registry, replayed = None, task_file
        if first["method"].get("status") != "ran":
            continue
        if "learned" in first["method"]:  # the method's own copy, with the skill it learned
            registry = registry_for(cfg.skills_dir)
            replayed = task_file.with_name(first["method"]["task_file"])
        path = cfg.out / "videos" / f"{family}.mp4"
        replay = record_replay(replayed, first["eval_seed"], first["robots"], path, registry)
        videos[family] = str(replay.relative_to(cfg.out))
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
            "resume": cfg.resume,
            "seed_derivation": f"row k evaluates scenes (seed + {ROW_SEED_STRIDE} k) + i, "
            "method and baseline alike",
            "baseline_budget": cfg.budget.to_json(),
            "baseline_train_seeds": list(TRAIN_SEEDS),
            "contact_baseline_train_seeds": list(cfg.baseline_seeds),
            "contact_learning": {**cfg.learn.to_json(), "seed": LEARN_SEED},
        },
        "sensing": {"mode": cfg.sensing, "note": SENSING_NOTE},
        "table_i": rows,
        "table_ii": table_ii,
        "videos": videos,
        "parts": parts_kept.summary(),
        "wall_s": round(time.perf_counter() - t0, 1),  # this run's: resumed parts took theirs
    }
