"""``lfdc bench``: rerun the paper's tables (``paper``) and measure speeds (``perf``).

The heavy stack (OpenCV, torch, SB3, casadi) is imported inside the command bodies.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Literal

import typer

from lfdc.cli.options import MAX_TRIALS, check_outputs, ray_option

if TYPE_CHECKING:
    from lfdc.bench_paper.paper import PaperConfig

bench_app = typer.Typer(
    help="Rerun the paper's evaluation (paper) and measure speeds (perf).",
    no_args_is_help=True,
)
DEFAULT_PAPER_OUT = Path("bench/results/paper")
DEFAULT_PERF_OUT = Path("bench/results/perf.json")


@bench_app.command("paper")
def paper(
    trials: Annotated[
        int | None,
        typer.Option("--trials", min=1, max=MAX_TRIALS, help="per row [default: 30, --quick 4]"),
    ] = None,
    quick: Annotated[
        bool, typer.Option("--quick", help="few trials and tiny budgets: minutes, not hours")
    ] = False,
    sensing: Annotated[
        Literal["camera", "state"], typer.Option("--sensing", help="what the method perceives")
    ] = "camera",
    out: Annotated[Path, typer.Option("--out", help="folder for results.json, report.md")] = (
        DEFAULT_PAPER_OUT
    ),
    seed: Annotated[int, typer.Option("--seed", help="evaluation seed base")] = 1000,
    workers: Annotated[int, typer.Option("--workers", min=1, max=256)] = 2,
    compare: Annotated[
        Path | None,
        typer.Option("--compare", help="fail if a rate is > 10 points below this results.json"),
    ] = None,
    ray: Annotated[str | None, ray_option()] = None,
    resume: Annotated[
        bool,
        typer.Option(
            "--resume", help="take finished parts from OUT/parts made with the same settings"
        ),
    ] = False,
    status: Annotated[
        bool,
        typer.Option(
            "--status",
            help="say which parts of the run in OUT are kept and what is left; run nothing",
        ),
    ] = False,
) -> None:
    """Table I and II: demos, compile, learn where needed, method and fair baseline."""
    from lfdc.bench_paper.compare import regressions
    from lfdc.bench_paper.paper import FULL_TRIALS, QUICK_TRIALS, PaperConfig, run_paper
    from lfdc.bench_paper.report import write_report
    from lfdc.errors import LfdcError
    from lfdc.files import atomic_write_text
    from lfdc.runtime.backend import backend_from_options, connect_backend

    if out.exists() and not out.is_dir():
        raise LfdcError(f"{out}: --out must be a folder, and this is a file")
    if trials is None:
        trials = QUICK_TRIALS if quick else FULL_TRIALS
    if status:
        _print_status(
            PaperConfig(out=out, trials=trials, quick=quick, sensing=sensing, seed=seed,
                        workers=workers)
        )  # fmt: skip
        return
    check_outputs([compare] if compare else [], [out / "results.json", out / "report.md"])
    committed = None
    if compare is not None:
        try:
            committed = json.loads(compare.read_text())
        except (OSError, ValueError) as exc:
            raise LfdcError(f"{compare}: cannot read committed results: {exc}") from None
    backend = backend_from_options(ray, workers)
    connect_backend(backend)
    cfg = PaperConfig(
        out=out, trials=trials, quick=quick, sensing=sensing, seed=seed, workers=workers,
        ray_address=backend.ray_address, resume=resume,
    )  # fmt: skip
    out.mkdir(parents=True, exist_ok=True)
    results = run_paper(cfg, log=lambda line: typer.echo(line, err=True))
    atomic_write_text(out / "results.json", json.dumps(results, indent=2) + "\n")
    write_report(results, out)
    typer.echo(f"wrote {out / 'results.json'} and {out / 'report.md'} ({results['wall_s']:.0f} s)")
    if committed is not None:
        problems = regressions(results, committed)
        for line in problems:
            typer.echo(f"regression: {line}", err=True)
        if problems:
            raise typer.Exit(1)


def _print_status(cfg: PaperConfig) -> None:
    """The parts of the run in ``cfg.out``: kept (where, when) or still to run."""
    from rich.console import Console
    from rich.table import Table

    from lfdc.bench_paper.status import run_status

    state = run_status(cfg)
    table = Table("state", "training", "made at")
    table.add_column("part", no_wrap=True)
    for part in state.parts:
        made = part.made or {}
        where = f"{str(made.get('commit', '?'))[:8]} {made.get('finished_utc', '?')}"
        budget = f"{part.planned.training_s / 60:.0f} min" if part.planned.training_s else "-"
        table.add_row(
            "kept" if part.kept else "to run", budget, where if part.kept else "", part.planned.name
        )
    console = Console()
    console.print(table)
    for c in state.checkpoints:
        console.print(f"checkpoint {c.folder}: {c.env_steps} env steps, {c.wall_s / 60:.1f} min")
    left = state.training_left_s()
    console.print(
        f"{len(state.parts) - len(state.to_run)} of {len(state.parts)} parts kept in "
        f"{cfg.out}; {len(state.to_run)} to run, up to {left / 3600:.1f} h of training "
        "(their trials and demos come on top)"
    )


@bench_app.command("perf")
def perf(
    out: Annotated[Path, typer.Option("--out", help="results file")] = DEFAULT_PERF_OUT,
    runs: Annotated[int, typer.Option("--runs", min=1, max=100, help="runs per figure")] = 3,
) -> None:
    """Compile, simulator, planner and SAC speeds, medians of RUNS runs."""
    from lfdc.bench_paper.perf import run_perf
    from lfdc.files import atomic_write_text

    check_outputs([], [out])
    results = run_perf(runs, log=lambda line: typer.echo(line, err=True))
    atomic_write_text(out, json.dumps(results, indent=2) + "\n")
    typer.echo(f"wrote {out}")


def register(app: typer.Typer) -> None:
    """Add the ``bench`` command group to the ``lfdc`` app."""
    app.add_typer(bench_app, name="bench")
