"""``lfdc baseline``: train and evaluate the paper's naive-SAC baseline (the behaviour
tasks and colour sorting).

torch and stable-baselines3 are imported inside the command bodies, so other commands keep
starting fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfdc.cli.options import (
    LEGACY_SEED_MODULUS,
    MAX_TRAIN_STEPS,
    MAX_TRIALS,
    check_outputs,
    seed_option,
)
from lfdc.robot import MAX_ROBOTS

baseline_app = typer.Typer(
    help="The paper's naive-SAC baseline with hand-made rewards (intruder_attack, leader_follower).",
    no_args_is_help=True,
)


@baseline_app.command("train")
def train(
    family: Annotated[
        str, typer.Argument(help="intruder_attack, leader_follower or colour_sorting")
    ],
    out: Annotated[
        Path, typer.Option("-o", "--out", help="model to write (.zip; folders created)")
    ],
    robots: Annotated[int, typer.Option("--robots", min=2, max=MAX_ROBOTS)] = 3,
    steps: Annotated[
        int,
        typer.Option("--steps", min=1, max=MAX_TRAIN_STEPS, help="env steps (10 Hz control)"),
    ] = 40_000,
    seed: Annotated[
        int, seed_option("SAC and training-scene seed (any integer)", LEGACY_SEED_MODULUS)
    ] = 0,
) -> None:
    """Train SAC (MLP 64x64) on random scenes of FAMILY and save the model with its budget."""
    from rich.console import Console
    from rich.progress import Progress

    from lfdc.runtime.baseline.env import check_family
    from lfdc.runtime.baseline.train import TrainConfig, train_baseline

    check_family(family)
    check_outputs([], [out])
    config = TrainConfig(family=family, robots=robots, steps=steps, seed=seed)
    with Progress(console=Console(stderr=True), transient=True) as bar:
        job = bar.add_task(f"{family} x{robots}: env steps", total=steps)
        manifest = train_baseline(
            config, out, on_progress=lambda done, _total: bar.update(job, completed=done)
        )
    typer.echo(
        f"wrote {out}: {manifest.env_steps} steps ({manifest.episodes} episodes) in "
        f"{manifest.train_wall_s:.0f} s, training success rate "
        f"{manifest.train_success_rate:.1%} over the last episodes"
    )


@baseline_app.command("eval")
def eval_(
    model: Annotated[Path, typer.Argument(help="model written by 'lfdc baseline train'")],
    trials: Annotated[int, typer.Option("--trials", min=1, max=MAX_TRIALS)] = 30,
    seed: Annotated[int, seed_option("trial i runs on scene seed seed+i (any integer)")] = 0,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="write results here (folders created)")
    ] = None,
) -> None:
    """Run the model on TRIALS unseen random scenes, judged by the runtime's success checks."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from lfdc.runtime.baseline.train import evaluate_baseline

    check_outputs([model], [json_out])
    console = Console()
    with Progress(console=Console(stderr=True), transient=True) as bar:
        job = bar.add_task("trials", total=trials)
        report = evaluate_baseline(
            model, trials=trials, seed=seed, on_result=lambda _: bar.advance(job)
        )
    table = Table(title=f"{report.task} x{report.robots}: {report.successes}/{trials} succeeded")
    for column in ("trial", "scene seed", "outcome", "return", "reason"):
        table.add_column(column)
    for t in report.trials:
        style = "green" if t.outcome == "success" else "red"
        table.add_row(
            str(t.index), str(t.scene_seed), f"[{style}]{t.outcome}[/]",
            f"{t.metrics.get('episode_return', 0.0):.1f}", t.reason,
        )  # fmt: skip
    console.print(table)
    console.print(
        f"success rate {report.success_rate:.1%} ({report.successes}/{trials}), "
        f"{report.wall_s:.1f} s"
    )
    if json_out is not None:
        report.save(json_out)
        console.print(f"wrote {json_out}")


def register(app: typer.Typer) -> None:
    """Add the ``baseline`` command group to the ``lfdc`` app."""
    app.add_typer(baseline_app, name="baseline")
