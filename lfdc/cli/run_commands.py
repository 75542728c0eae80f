"""``lfdc run`` and ``lfdc eval``: execute a task file in the simulator, once or many times.

Heavy imports (pymunk, casadi, OpenCV) stay inside the command bodies so that ``lfdc
validate`` keeps starting fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from lfdc.cli.options import MAX_TRIALS, MAX_WORKERS, check_outputs, seed_option
from lfdc.robot import MAX_ROBOTS

if TYPE_CHECKING:
    from lfdc.dsl.graph import TaskGraph
    from lfdc.skills_lib.registry import SkillRegistry


def _load_checked(task_file: Path) -> TaskGraph:
    """The task graph of a file that passes every check (else a one-line-per-problem error)."""
    from lfdc.dsl.taskfile import load_task
    from lfdc.errors import TaskFileError

    doc = load_task(task_file)
    problems = doc.problems()
    if problems:
        raise TaskFileError(problems)
    return doc.task


SkillsOption = Annotated[
    Path | None,
    typer.Option(
        "--skills", help="skill store (default: $LFDC_SKILLS, else the per-user data folder)"
    ),
]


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
    from lfdc.runtime.preflight import require_skills
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    registry = registry_with_store(SkillStore(skills_dir))
    require_skills(task, registry, str(task_file))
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
    task = _load_checked(task_file)
    sensing_kind, fault_kinds = _sensing_and_faults(sensing, faults)
    registry = _require_skills(task, task_file, skills_dir)
    if scene_file is not None:
        if robots is not None:
            raise LfdcError("--robots applies to random scenes; edit the scene file instead")
        scene = load_scene(scene_file)
    else:
        scene = evaluation_scene(task_family(task).name, seed, robots, variants=variants)
    console = Console(stderr=True)
    recorder = _Recorder(scene, record) if record is not None else None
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
    workers: Annotated[
        int | None,
        typer.Option("--workers", min=1, max=MAX_WORKERS, help="processes; default: one per core"),
    ] = None,
    skills_dir: SkillsOption = None,
    sensing: SensingOption = "camera",
    faults: FaultsOption = None,
    variants: VariantsOption = False,
) -> None:
    """Run TASK on many random scenes of its family, in parallel, and report the success rate."""
    from rich.console import Console
    from rich.progress import Progress
    from rich.table import Table

    from lfdc.runtime.evaluate import evaluate

    check_outputs([task_file], [json_out])
    task = _load_checked(task_file)
    sensing_kind, fault_kinds = _sensing_and_faults(sensing, faults)
    registry = _require_skills(task, task_file, skills_dir)
    console = Console()
    with Progress(console=Console(stderr=True), transient=True) as bar:
        job = bar.add_task(f"{task.task}: trials", total=trials)
        report = evaluate(
            task,
            trials=trials,
            seed=seed,
            robots=robots,
            workers=workers,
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
    console.print(
        f"success rate {report.success_rate:.1%} ({report.successes}/{trials}), "
        f"{report.wall_s:.1f} s on {report.workers} worker(s)"
    )
    if json_out is not None:
        report.save(json_out)
        typer.echo(f"wrote {json_out}")


class _Recorder:
    """Writes the camera's view of a run to an mp4 (temporary file, renamed at the end)."""

    def __init__(self, scene: object, out: Path) -> None:
        import os
        import tempfile

        import cv2

        from lfdc.errors import LfdcError, VideoError
        from lfdc.files import cannot_write
        from lfdc.sim.camera import OverheadCamera

        if out.suffix.lower() != ".mp4":
            raise LfdcError(f"{out}: the video must be an .mp4 file")
        self.out = out
        cam_spec, table = scene.camera, scene.table  # type: ignore[attr-defined]
        self.camera = OverheadCamera(cam_spec, table)
        try:
            out.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp.mp4", dir=out.parent)
        except OSError as exc:
            raise cannot_write(out, exc) from None
        os.close(fd)
        self.tmp = Path(tmp)
        size = (cam_spec.width_px, cam_spec.height_px)
        fourcc = cv2.VideoWriter_fourcc(*"mp4v")  # type: ignore[attr-defined]
        self.writer = cv2.VideoWriter(tmp, fourcc, cam_spec.fps, size)
        if not self.writer.isOpened():
            self.tmp.unlink(missing_ok=True)
            raise VideoError(f"{out}: cannot open an mp4v video writer")
        self.every = max(1, round(60.0 / cam_spec.fps))
        self.steps = 0
        self.sensed: object = None  # what the executor acted on, drawn over each frame
        self.robot_ids: list[int] = [r.id for r in scene.robots]  # type: ignore[attr-defined]

    def note(self, executor: object) -> None:
        self.sensed = executor.sensor.last_sensed  # type: ignore[attr-defined]

    def on_step(self, world: object) -> None:
        from lfdc.runtime.camera_sensing import draw_sensed

        if self.steps % self.every == 0:
            frame = self.camera.render(world.state())  # type: ignore[attr-defined]
            if self.sensed is not None:
                h = self.camera.homography_table_to_pixel
                frame = draw_sensed(frame, self.sensed, self.robot_ids, h)  # type: ignore[arg-type]
            self.writer.write(frame)
        self.steps += 1

    def close(self) -> None:
        import os

        from lfdc.files import cannot_write

        self.writer.release()
        try:
            os.chmod(self.tmp, 0o644)
            os.replace(self.tmp, self.out)
        except OSError as exc:
            self.tmp.unlink(missing_ok=True)
            raise cannot_write(self.out, exc) from None

    def abort(self) -> None:
        self.writer.release()
        self.tmp.unlink(missing_ok=True)


def register(app: typer.Typer) -> None:
    """Add ``run`` and ``eval`` to the ``lfdc`` app."""
    app.command("run")(run)
    app.command("eval")(eval_)
