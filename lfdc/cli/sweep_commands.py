"""``lfdc sweep``: a grid of edited task files, each evaluated, gathered into one table, one
JSON and one plot (:mod:`lfdc.runtime.sweep` does the work)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from lfdc.cli.options import MAX_TRIALS, WorkersOption, check_outputs, ray_option, seed_option
from lfdc.cli.run_commands import FaultsOption, SensingOption, SkillsOption, VariantsOption
from lfdc.robot import MAX_ROBOTS

if TYPE_CHECKING:
    from lfdc.runtime.sweep import Axis

# Most grid points one sweep evaluates: beyond this a sweep is a typo, not a plan.
MAX_POINTS = 1000


def _robot_counts(text: str | None) -> list[int | None]:
    from lfdc.errors import LfdcError

    if text is None:
        return [None]
    try:
        counts = [int(part) for part in text.split(",")]
    except ValueError:
        raise LfdcError(f"--robots {text}: write counts like 3,5,8") from None
    if any(not 1 <= n <= MAX_ROBOTS for n in counts):
        raise LfdcError(f"--robots {text}: every count must be in 1..{MAX_ROBOTS}")
    return list(counts)


def sweep(
    task_file: Annotated[Path, typer.Argument(help="task file (.yaml)")],
    sets: Annotated[
        list[str] | None,
        typer.Option("--set", help="PATH=V1,V2 (e.g. segments.s_encircle.goal.radius_m=0.1,0.14)"),
    ] = None,
    robots: Annotated[
        str | None, typer.Option("--robots", help="robot counts, e.g. 3,5,8 (default: family's)")
    ] = None,
    trials: Annotated[
        int, typer.Option("--trials", min=1, max=MAX_TRIALS, help="trials per point")
    ] = 30,
    seed: Annotated[int, seed_option("trial i of every point runs on scene seed seed+i")] = 0,
    out: Annotated[
        Path, typer.Option("--out", "-o", help="folder: sweep.json, sweep.png, tasks/")
    ] = Path("sweep"),
    workers: WorkersOption = None,
    skills_dir: SkillsOption = None,
    sensing: SensingOption = "camera",
    faults: FaultsOption = None,
    variants: VariantsOption = False,
    ray: Annotated[str | None, ray_option()] = None,
) -> None:
    """Evaluate TASK on a grid of edited copies (--set and --robots); one table, JSON, plot."""
    from rich.console import Console
    from rich.progress import Progress

    from lfdc.cli.run_commands import _require_skills, _sensing_and_faults
    from lfdc.errors import LfdcError
    from lfdc.runtime.backend import backend_from_options, connect_backend
    from lfdc.runtime.sweep import build_grid, parse_set, run_sweep

    if out.exists() and not out.is_dir():
        raise LfdcError(f"{out}: --out must be a folder, and this is a file")
    check_outputs([task_file], [out / "sweep.json", out / "sweep.png"])
    axes = [parse_set(text) for text in sets or []]
    counts = _robot_counts(robots)
    n_points = len(counts) * _product(len(a.values) for a in axes)
    if n_points > MAX_POINTS:
        raise LfdcError(f"the grid has {n_points} points; at most {MAX_POINTS}")
    sensing_kind, fault_kinds = _sensing_and_faults(sensing, faults)
    registry = _require_skills(_load_first(task_file, skills_dir), task_file, skills_dir)
    points = build_grid(task_file, axes, counts, registry)
    backend = backend_from_options(ray, workers)
    connect_backend(backend)
    with Progress(console=Console(stderr=True), transient=True) as bar:
        job = bar.add_task(f"sweep: {len(points)} points", total=len(points) * trials)
        results = run_sweep(
            points, trials=trials, seed=seed, backend=backend, registry=registry,
            sensing=sensing_kind, faults=fault_kinds, variants=variants,  # type: ignore[arg-type]
            on_result=lambda _: bar.advance(job),
        )  # fmt: skip
    results["task_file"] = str(task_file)
    results["axes"] = {a.path: list(a.values) for a in axes} | {"robots": counts}
    _write(results, points, out)
    Console().print(_table(results, axes))
    typer.echo(f"wrote {out / 'sweep.json'}, {out / 'sweep.png'} and {len(points)} task files")


def _product(sizes: Any) -> int:
    n = 1
    for size in sizes:
        n *= size
    return n


def _load_first(task_file: Path, skills_dir: Path | None) -> Any:
    from lfdc.cli.run_commands import _load_checked

    return _load_checked(task_file, skills_dir)


def _write(results: dict[str, Any], points: list[Any], out: Path) -> None:
    """The edited task files (comments kept), the JSON and the plot, each atomically."""
    import json

    from lfdc.files import atomic_write_text

    for k, (point, row) in enumerate(zip(points, results["points"], strict=True)):
        name = f"tasks/point_{k:03d}.yaml"
        point.doc.save(out / name)
        row["task_file"] = name
    atomic_write_text(out / "sweep.json", json.dumps(results, indent=2) + "\n")
    plot_sweep(results, out / "sweep.png")


def plot_sweep(results: dict[str, Any], out: Path) -> None:
    """Success rate against the first axis, one line per value of the others (PNG)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lfdc.files import atomic_write_bytes

    names = [k for k in results["axes"] if k != "robots"]
    x_name = names[0] if names else "robots"

    def x_of(row: dict[str, Any]) -> Any:
        return row["values"][x_name] if names else row["robots"]

    lines: dict[str, list[tuple[Any, float]]] = {}
    for row in results["points"]:
        rest = {k: v for k, v in row["values"].items() if k != x_name}
        if names and row["robots"] is not None:
            rest["robots"] = row["robots"]
        label = ", ".join(f"{k.rpartition('.')[2]}={v}" for k, v in rest.items()) or "all"
        lines.setdefault(label, []).append((x_of(row), 100 * row["success_rate"]))
    xs = list(dict.fromkeys(x_of(row) for row in results["points"]))
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in xs)
    fig, ax = plt.subplots(figsize=(7, 4))
    for label, pts in lines.items():
        pos = [p[0] if numeric else xs.index(p[0]) for p in pts]
        ax.plot(pos, [p[1] for p in pts], marker="o", label=label)
    if not numeric:
        ax.set_xticks(range(len(xs)), [str(v) for v in xs])
    ax.set_xlabel(x_name)
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(-5, 105)
    ax.set_title(f"{results['task_file']}: {results['trials_per_point']} trials a point")
    ax.legend(fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(out, buf.getvalue())


def _table(results: dict[str, Any], axes: list[Axis]) -> Any:
    from rich.table import Table

    n = results["trials_per_point"]
    title = f"sweep of {results['task_file']}: {n} trials a point, seeds {results['seed']}+i"
    table = Table(title=title)
    for axis in axes:
        table.add_column(axis.path.rpartition(".")[2] or axis.path)
    for column in ("robots", "success", "rate", "mean sim s"):
        table.add_column(column, justify="right")
    for row in results["points"]:
        cells = [str(row["values"][a.path]) for a in axes]
        cells += ["-" if row["robots"] is None else str(row["robots"])]
        cells += [f"{row['successes']}/{n}", f"{row['success_rate']:.0%}"]
        cells += [f"{row['mean_sim_time_s']:.1f}"]
        table.add_row(*cells)
    where = f"{results['backend']}, {results['workers']} workers, {results['wall_s']:.1f} s"
    rerun = results["retried_jobs"]
    table.caption = where + (f"; {rerun} trials rerun after a worker was lost" if rerun else "")
    return table


def register(app: typer.Typer) -> None:
    """Add ``sweep`` to the ``lfdc`` app."""
    app.command("sweep")(sweep)


__all__ = ["register"]
