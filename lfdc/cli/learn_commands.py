"""``lfdc learn``: learn the contact skills a task file's ``learn:`` list names, with SAC.

torch and stable-baselines3 are imported inside the command body, so other commands keep
starting fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfdc.cli.options import MAX_WORKERS, ray_option


def learn(
    task_file: Annotated[Path, typer.Argument(help="task file with a learn: list")],
    demos: Annotated[Path, typer.Option("--demos", help="folder of demo videos (.mp4)")],
    skill: Annotated[str | None, typer.Option("--skill", help="learn only this skill")] = None,
    budget: Annotated[
        str, typer.Option("--budget", help="wall clock per skill: 30m, 90s, 1h")
    ] = "30m",
    reward: Annotated[
        str, typer.Option("--reward", help="full, ik, classifier or naive (Table II)")
    ] = "full",
    seed: Annotated[int, typer.Option("--seed", help="SAC, scene and classifier seed")] = 0,
    skills: Annotated[
        Path | None, typer.Option("--skills", help="skill store (default $LFDC_SKILLS or per-user)")
    ] = None,
    seeds: Annotated[
        str | None,
        typer.Option("--seeds", help="one run per seed, e.g. 0,1,2, in parallel (pool or --ray)"),
    ] = None,
    workers: Annotated[
        int | None,
        typer.Option("--workers", min=1, max=MAX_WORKERS, help="--seeds: processes at once"),
    ] = None,
    ray: Annotated[str | None, ray_option()] = None,
) -> None:
    """Learn each missing skill of TASK_FILE (or --skill) and store it; a rerun resumes."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from lfdc.skills_lib.learned.learn_task import learn_task, parse_budget
    from lfdc.skills_lib.store import SkillStore

    budget_s = parse_budget(budget)
    store = SkillStore(skills)
    if seeds is not None:
        _learn_seeds(task_file, demos, store, seeds, skill, budget_s, reward, workers, ray)
        return
    columns = (
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.fields[steps]} steps, {task.fields[minutes]:.1f}/{task.total:.1f} min"),
        TextColumn("success {task.fields[success]}"),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=Console(stderr=True)) as bar:

        def progress_for(name: str):  # type: ignore[no-untyped-def]
            job = bar.add_task(name, total=budget_s / 60.0, steps=0, minutes=0.0, success="-")

            def update(steps: int, minutes: float, rate: float | None) -> None:
                shown = "-" if rate is None else f"{rate:.0%}"
                bar.update(job, completed=minutes, steps=steps, minutes=minutes, success=shown)

            return update

        records = learn_task(
            task_file, demos, store, skill=skill, budget_s=budget_s, reward=reward, seed=seed,
            on_progress=progress_for,
        )  # fmt: skip
    for rec in records:
        m = rec.result.metrics()
        prior = m.get("prior_alone_eval", {}).get("success_rate")
        prior_text = "" if prior is None else f", prior alone {prior:.0%}"
        typer.echo(
            f"stored {rec.ref} in {rec.folder}: {m['env_steps']} env steps in "
            f"{m['train_wall_s'] / 60:.1f} min, success {m['eval']['success_rate']:.0%} on "
            f"{m['eval']['trials']} held-out scenes{prior_text}"
        )


def _learn_seeds(
    task_file: Path, demos: Path, store: object, seeds_text: str, skill: str | None,
    budget_s: float, reward: str, workers: int | None, ray: str | None,
) -> None:  # fmt: skip
    """``--seeds``: every seed a backend job; the task file points at the best seed's skill."""
    from rich.console import Console
    from rich.progress import Progress

    from lfdc.errors import LfdcError
    from lfdc.runtime.backend import backend_from_options, connect_backend
    from lfdc.skills_lib.learned.learn_seeds import learn_seeds
    from lfdc.skills_lib.learned.spec import check_reward_mode

    try:
        seeds = list(dict.fromkeys(int(part) for part in seeds_text.split(",")))
    except ValueError:
        raise LfdcError(f"--seeds {seeds_text}: write seeds like 0,1,2") from None
    check_reward_mode(reward)
    backend = backend_from_options(ray, workers, start_method="spawn")
    connect_backend(backend)
    with Progress(console=Console(stderr=True), transient=True) as bar:
        job = bar.add_task(f"learning {len(seeds)} seeds", total=len(seeds))
        records, rerun = learn_seeds(
            task_file, demos, store, seeds=seeds, backend=backend, skill=skill,  # type: ignore[arg-type]
            budget_s=budget_s, reward=reward, on_seed=lambda _s: bar.advance(job),
        )  # fmt: skip
    for rec in records:
        typer.echo(
            f"seed {rec.seed}: stored {rec.ref} in {rec.folder}: {rec.metrics['env_steps']} env "
            f"steps, success {rec.success_rate:.0%} on {rec.metrics['eval']['trials']} held-out scenes"
        )
    if rerun:
        typer.echo(f"{rerun} run(s) rerun after a worker was lost")
    typer.echo(f"{task_file} now names the best seed's skill")


def register(app: typer.Typer) -> None:
    app.command("learn")(learn)


__all__ = ["register"]
