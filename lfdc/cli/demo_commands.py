"""``lfdc demo``: record teleoperated demonstration videos of the paper's tasks."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfdc.cli.options import MAX_TRIALS, check_outputs, seed_option
from lfdc.errors import LfdcError
from lfdc.robot import MAX_ROBOTS

demo_app = typer.Typer(
    help="Record demonstration videos (with ground truth beside them).", no_args_is_help=True
)


def _check_task(task: str) -> None:
    from lfdc.sim.families import FAMILIES

    FAMILIES.get(task)  # an unknown name is a one-line error naming the known ones


@demo_app.command("list")
def list_tasks() -> None:
    """Print the task family names, one a line."""
    from lfdc.sim.families import FAMILIES

    for name in FAMILIES.names():
        typer.echo(name)


@demo_app.command("record")
def record(
    task: Annotated[str, typer.Argument(help="Task family, see 'lfdc demo list'.")],
    out: Annotated[
        Path,
        typer.Option(
            "-o",
            "--out",
            help="Video file (.mp4), or a folder with --count (missing folders are created).",
        ),
    ],
    robots: Annotated[
        int | None,
        typer.Option(
            "--robots", min=1, max=MAX_ROBOTS, help="Robot count (task default if unset)."
        ),
    ] = None,
    seed: Annotated[int, seed_option("Scene, teleoperator and camera seed (any integer).")] = 0,
    count: Annotated[
        int | None,
        typer.Option(
            "--count", min=1, max=MAX_TRIALS, help="Record this many demos into the folder OUT."
        ),
    ] = None,
    clean: Annotated[
        bool, typer.Option("--clean", help="No camera effects (noise, blur, light, tilt).")
    ] = False,
) -> None:
    """Record one demonstration (or --count of them) as mp4 + <video>.truth.json."""
    _check_task(task)
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    from lfdc.sim.demonstrators.record import record_demo, record_successful_demos
    from lfdc.sim.scene import EffectsSpec

    effects = EffectsSpec(seed=seed) if clean else None
    if count is None:
        if out.suffix.lower() != ".mp4":
            raise LfdcError(f"{out}: the video must be an .mp4 file (use --count N for a folder)")
        from lfdc.sim.groundtruth import truth_path_for

        check_outputs([], [out, truth_path_for(out)])
        with Progress(TextColumn("{task.description}"), BarColumn(), transient=True) as bar:
            bar.add_task(f"recording {task} seed {seed}", total=None)
            path = record_demo(task, seed, robots, out, effects=effects)
        from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for

        truth = DemoGroundTruth.load(truth_path_for(path))
        note = "" if truth.success else " (warning: the task did not succeed in this demo)"
        typer.echo(
            f"wrote {path} ({truth.frame_count} frames) and {truth_path_for(path).name}{note}"
        )
        return
    if out.suffix:
        raise LfdcError(f"{out}: with --count, -o must be a folder")
    check_outputs([], [out], folders=True)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        from lfdc.files import cannot_write

        raise cannot_write(out, exc) from None
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
    )
    with Progress(*columns) as bar:
        job = bar.add_task(f"recording {task}", total=count)
        record_successful_demos(
            task, count, seed, robots, out, clean=clean, on_recorded=lambda _: bar.advance(job)
        )
    typer.echo(f"wrote {count} demonstrations to {out}")


def register(app: typer.Typer) -> None:
    """Add the ``demo`` command group to the ``lfdc`` app."""
    app.add_typer(demo_app, name="demo")
