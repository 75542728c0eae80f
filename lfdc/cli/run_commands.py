"""``lfdc run`` and ``lfdc eval``: execute a task file in the simulator, once or many times.

Heavy imports (pymunk, casadi, OpenCV) stay inside the command bodies so that ``lfdc
validate`` keeps starting fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from lfdc.cli.options import (
    MAX_TRIALS,
    SkillsOption,
    WorkersOption,
    check_outputs,
    ray_option,
    seed_option,
    task_registry,
)
from lfdc.robot import MAX_ROBOTS

if TYPE_CHECKING:
    from lfdc.dsl.graph import TaskGraph
    from lfdc.skills_lib.registry import SkillRegistry


def _load_checked(task_file: Path, skills_dir: Path | None) -> TaskGraph:
    """The task graph of a file that passes every check, its skills looked up as ``lfdc
    validate --skills`` does (else a one-line-per-problem error)."""
    from lfdc.dsl.taskfile import load_task
    from lfdc.errors import TaskFileError

    doc = load_task(task_file)
    problems = doc.problems(task_registry(doc.task, skills_dir))
    if problems:
        raise TaskFileError(problems)
    return doc.task


SensingOption = Annotated[
    str,
    typer.Option(
        "--sensing",
        help="what the robots act on: camera (rendered, tracked, one frame late) or state",
    ),
]
VariantsOption = Annotated[
    bool,
    typer.Option(
        "--variants", help="harder random scenes: a moving intruder in half the intruder scenes"
    ),
]
FaultsOption = Annotated[
    str | None,
    typer.Option("--faults", help="faults drawn per trial from its seed: hand,marker,stuck,slip"),
]


def _sensing_and_faults(sensing: str, faults: str | None) -> tuple[str, tuple[str, ...]]:
    """Checked ``--sensing`` and ``--faults`` values (one clear error for a bad name)."""
    from lfdc.errors import LfdcError
    from lfdc.runtime.camera_sensing import SENSING_KINDS
    from lfdc.sim.faults import parse_faults

    if sensing not in SENSING_KINDS:
        raise LfdcError(f"--sensing: '{sensing}' is not one of {', '.join(SENSING_KINDS)}")
    return sensing, parse_faults(faults)


def _require_skills(task: TaskGraph, task_file: Path, skills_dir: Path | None) -> SkillRegistry:
    """The apriori skills and the store's learned ones, holding every skill the task runs:
    else one line naming the missing one, before any work."""
    from lfdc.dsl.checks import bare_skill_resolutions
    from lfdc.runtime.preflight import require_skills
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    registry = registry_with_store(SkillStore(skills_dir))
    require_skills(task, registry, str(task_file))
    for seg_id, name, ref in bare_skill_resolutions(task, registry):  # as lfdc validate says
        typer.echo(f"{seg_id}: skill '{name}' resolves to {ref}", err=True)
    return registry


def run(
    task_file: Annotated[Path, typer.Argument(help="task file (.yaml)")],
    scene_file: Annotated[
        Path | None, typer.Option("--scene", help="scene file; default: a random one")
    ] = None,
    seed: Annotated[int, seed_option("seed of the random scene (any integer)")] = 0,
    robots: Annotated[
        int | None,
        typer.Option("--robots", min=1, max=MAX_ROBOTS, help="robots in the random scene"),
    ] = None,
    record: Annotated[
        Path | None,
        typer.Option("--record", help="write the overhead view to this .mp4 (folders created)"),
    ] = None,
    quiet: Annotated[bool, typer.Option("--quiet", help="no live progress line")] = False,
    skills_dir: SkillsOption = None,
    sensing: SensingOption = "camera",
    faults: FaultsOption = None,
    variants: VariantsOption = False,
) -> None:
    """Run TASK once in the simulator and judge it; exit 1 if it fails."""
    from contextlib import nullcontext

    from rich.console import Console
    from rich.live import Live
    from rich.table import Table

    from lfdc.errors import ExecutionError, LfdcError
    from lfdc.runtime.trial import run_trial, task_family
    from lfdc.sim.generate import evaluation_scene
    from lfdc.sim.scene import load_scene

    check_outputs([task_file, scene_file], [record])
    if record is not None and record.suffix.lower() != ".mp4":
        raise LfdcError(f"{record}: the video must be an .mp4 file")
    task = _load_checked(task_file, skills_dir)
    sensing_kind, fault_kinds = _sensing_and_faults(sensing, faults)
    registry = _require_skills(task, task_file, skills_dir)
    if scene_file is not None:
        if robots is not None:
            raise LfdcError("--robots applies to random scenes; edit the scene file instead")
        scene = load_scene(scene_file)
    else:
        scene = evaluation_scene(task_family(task).name, seed, robots, variants=variants)
    console = Console(stderr=True)
    from lfdc.runtime.recording import RunRecorder

    recorder = RunRecorder(scene, record) if record is not None else None
    try:
        with Live(console=console, transient=True) if not quiet else nullcontext() as live:

            def progress(executor: object) -> None:
                if recorder is not None:
                    recorder.note(executor)
                if live is not None and executor.ticks % 5 == 0:  # type: ignore[attr-defined]
                    live.update(executor.status_line())  # type: ignore[attr-defined]

            result = run_trial(
                task,
                scene,
                on_tick=progress,
                on_step=recorder.on_step if recorder is not None else None,
                registry=registry,
                sensing=sensing_kind,  # type: ignore[arg-type]
                faults=fault_kinds,
            )
        if recorder is not None:
            recorder.close()
    except BaseException:
        if recorder is not None:
            recorder.abort()
        raise
    table = Table(title=f"{task.task} on scene seed {scene.seed} ({len(scene.robots)} robots)")
    for column in ("segment", "state", "robots", "attempts", "start s", "end s", "reason"):
        table.add_column(column)
    for seg in result.segments:
        start, end = seg["started_s"], seg["ended_s"]
        table.add_row(
            seg["id"], seg["state"], ",".join(map(str, seg["robots"])), str(seg["attempts"]),
            "-" if start is None else f"{start:.2f}", "-" if end is None else f"{end:.2f}",
            seg["reason"],
        )  # fmt: skip
    Console().print(table)
    if record is not None:
        typer.echo(f"wrote {record}")
    if result.outcome != "success":
        raise ExecutionError(f"{task_file}: {result.reason}")
    typer.echo(f"success in {result.sim_time_s:.2f} s simulated: {result.reason}")


def eval_(
    task_file: Annotated[Path, typer.Argument(help="task file (.yaml)")],
    trials: Annotated[
        int, typer.Option("--trials", min=1, max=MAX_TRIALS, help="number of trials")
    ] = 30,
    seed: Annotated[int, seed_option("trial i runs on scene seed seed+i (any integer)")] = 0,
    robots: Annotated[
        int | None,
        typer.Option("--robots", min=1, max=MAX_ROBOTS, help="robots in every scene"),
    ] = None,
    json_out: Annotated[
        Path | None, typer.Option("--json", help="write results here (folders created)")
    ] = None,
    workers: WorkersOption = None,
    skills_dir: SkillsOption = None,
    sensing: SensingOption = "camera",
    faults: FaultsOption = None,
    variants: VariantsOption = False,
    ray: Annotated[str | None, ray_option()] = None,
) -> None:
    """Run TASK on many random scenes of its family, in parallel, and report the success rate."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from lfdc.runtime.backend import backend_from_options, connect_backend
    from lfdc.runtime.evaluate import evaluate

    check_outputs([task_file], [json_out])
    backend = backend_from_options(ray, workers)
    task = _load_checked(task_file, skills_dir)
    sensing_kind, fault_kinds = _sensing_and_faults(sensing, faults)
    registry = _require_skills(task, task_file, skills_dir)
    connect_backend(backend)
    console = Console()
    with Progress(console=Console(stderr=True), transient=True) as bar:
        job = bar.add_task(f"{task.task}: trials", total=trials)
        report = evaluate(
            task,
            trials=trials,
            seed=seed,
            robots=robots,
            backend=backend,
            task_file=str(task_file),
            on_result=lambda _: bar.advance(job),
            registry=registry,
            sensing=sensing_kind,  # type: ignore[arg-type]
            faults=fault_kinds,  # type: ignore[arg-type]
            variants=variants,
        )
    table = Table(title=f"{task.task}: {report.successes}/{trials} succeeded")
    for column in ("trial", "scene seed", "robots", "outcome", "sim s", "reason"):
        table.add_column(column)
    for t in report.trials:
        style = "green" if t.outcome == "success" else "red"
        table.add_row(
            str(t.index), str(t.scene_seed), str(t.robots), f"[{style}]{t.outcome}[/]",
            f"{t.sim_time_s:.1f}", t.reason,
        )  # fmt: skip
    console.print(table)
    where = "a Ray cluster of " if backend.kind == "ray" else ""
    rerun = report.extra.get("retried_jobs", 0)
    console.print(
        f"success rate {report.success_rate:.1%} ({report.successes}/{trials}), "
        f"{report.wall_s:.1f} s on {where}{report.workers} worker(s)"
        + (f"; {rerun} trial(s) rerun after a worker was lost" if rerun else "")
    )
    if json_out is not None:
        report.save(json_out)
        typer.echo(f"wrote {json_out}")


def register(app: typer.Typer) -> None:
    """Add ``run`` and ``eval`` to the ``lfdc`` app."""
    app.command("run")(run)
    app.command("eval")(eval_)
