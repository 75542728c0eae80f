"""``lfdc learn``: learn the contact skills a task file's ``learn:`` list names, with SAC.

torch and stable-baselines3 are imported inside the command body, so other commands keep
starting fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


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
) -> None:
    """Learn each missing skill of TASK_FILE (or --skill) and store it; a rerun resumes."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from lfdc.skills_lib.learned.learn_task import learn_task, parse_budget
    from lfdc.skills_lib.store import SkillStore

    budget_s = parse_budget(budget)
    store = SkillStore(skills)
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


def register(app: typer.Typer) -> None:
    app.command("learn")(learn)


__all__ = ["register"]
