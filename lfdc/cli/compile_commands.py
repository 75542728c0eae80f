"""``lfdc compile`` (video -> task file) and ``lfdc classifier train`` (the segment tree)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfdc.cli.options import LEGACY_SEED_MODULUS, seed_option

classifier_app = typer.Typer(
    help="Train and inspect the segment-skill classifier.", no_args_is_help=True
)


def compile(
    video: Annotated[Path, typer.Argument(help="demonstration video (any format OpenCV reads)")],
    output: Annotated[Path, typer.Option("-o", "--output", help="task file to write")],
    profile: Annotated[Path | None, typer.Option("--profile", help="camera profile YAML")] = None,
    debug_video: Annotated[
        Path | None, typer.Option("--debug-video", help="overlay tracks and keypoints")
    ] = None,
    timeline: Annotated[
        Path | None, typer.Option("--timeline", help="plot segments over time (PNG)")
    ] = None,
    tracks_out: Annotated[
        Path | None, typer.Option("--tracks", help="also save the tracks (.npz)")
    ] = None,
    name: Annotated[
        str | None, typer.Option("--name", help="task name (default: inferred)")
    ] = None,
    skills_dir: Annotated[
        Path | None,
        typer.Option(
            "--skills",
            help="skill store whose skills the task may reuse (default: $LFDC_SKILLS, else "
            "the per-user data folder)",
        ),
    ] = None,
) -> None:
    """Compile a demonstration video into a task file (missing output folders are created)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

    from lfdc.cli.options import check_outputs
    from lfdc.compiler.compile import compile_video
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    check_outputs([video, profile], [output, timeline, debug_video, tracks_out])
    registry = registry_with_store(SkillStore(skills_dir))  # stored skills are reused

    prof = None
    if profile is not None:
        from lfdc.compiler.vision.profile import load_camera_profile

        prof = load_camera_profile(profile)
    with Progress(
        TextColumn("[bold]tracking"),
        BarColumn(),
        TextColumn("{task.completed}/{task.total} frames"),
        TimeRemainingColumn(),
        transient=True,
    ) as bar:
        job = bar.add_task("track", total=None)

        def progress(done: int, total: int) -> None:
            bar.update(job, completed=done, total=total or None)

        result = compile_video(video, profile=prof, progress=progress, name=name, registry=registry)
    result.save(output)
    if tracks_out is not None:
        result.tracks.save(tracks_out)
    if timeline is not None:
        from lfdc.compiler.debug import write_timeline

        write_timeline(result, timeline)
    if debug_video is not None:
        from lfdc.compiler.debug import write_debug_video

        write_debug_video(result, video, debug_video)
    task = result.task
    typer.echo(
        f"wrote {output}: {task.family or task.task}, {len(task.entities.roles)} role(s), "
        f"{len(task.keypoints)} keypoints, {len(task.segments)} segments"
        + (f", to learn: {', '.join(s.skill for s in task.learn)}" if task.learn else "")
    )


@classifier_app.command("train")
def train_classifier(
    demos: Annotated[
        Path, typer.Option("--demos", help="folder of recorded demos (video + .truth.json)")
    ],
    record_per_task: Annotated[
        int,
        typer.Option(
            "--record-per-task",
            min=0,
            max=100_000,
            help="first record this many demos of each task into --demos",
        ),
    ] = 0,
    record_strong_per_task: Annotated[
        int,
        typer.Option(
            "--record-strong-per-task",
            min=0,
            max=100_000,
            help="and this many more through a poor camera (EffectsSpec.strong), so the tree "
            "learns segments as noise, blur and uneven light show them",
        ),
    ] = 0,
    seed: Annotated[
        int,
        seed_option(
            "seed of the tree (any integer); recorded demos use seeds seed*1000+1000+i "
            "(poor camera: +500)",
            LEGACY_SEED_MODULUS,
        ),
    ] = 0,
    version: Annotated[int, typer.Option(min=1, help="version to store it as")] = 7,
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", help="folder to write (default: the skill library)"),
    ] = None,
) -> None:
    """Train the segment classifier from labelled segments of recorded demos."""
    from rich.progress import track

    from lfdc.cli.options import check_outputs
    from lfdc.compiler import classifier as clf
    from lfdc.compiler.labelled import label_demo, label_sequences, training_matrix
    from lfdc.errors import LfdcError

    check_outputs([demos], [output], folders=True)
    if record_per_task or record_strong_per_task:
        from lfdc.sim.demonstrators.record import record_demo
        from lfdc.sim.families import FAMILIES
        from lfdc.sim.scene import EffectsSpec

        base = 1000 + 1000 * seed
        jobs = [(t, base + i, False) for t in FAMILIES.names() for i in range(record_per_task)]
        jobs += [
            (t, base + 500 + i, True)
            for t in FAMILIES.names()
            for i in range(record_strong_per_task)
        ]
        for task, demo_seed, strong in track(jobs, description="recording demos"):
            target = demos / f"{task}_{demo_seed}{'_strong' if strong else ''}.mp4"
            if not target.exists():
                fx = EffectsSpec.strong(demo_seed) if strong else None
                record_demo(task, demo_seed, None, target, effects=fx)
    videos = sorted(p for p in demos.glob("*.mp4") if p.with_name(p.name + ".truth.json").exists())
    if not videos:
        raise LfdcError(
            f"{demos}: no demo videos with ground truth (record them with `lfdc demo record`)"
        )
    from lfdc.sim.groundtruth import DemoGroundTruth, truth_path_for

    # A demonstration whose task failed (a robot stuck pushing) teaches the wrong labels.
    failed = [v for v in videos if not DemoGroundTruth.load(truth_path_for(v)).success]
    videos = [v for v in videos if v not in failed]
    if failed:
        typer.echo(
            f"skipping {len(failed)} failed demonstration(s): {', '.join(v.name for v in failed)}"
        )
    labelled = [label_demo(v) for v in track(videos, description="labelling demos")]
    x, y, sources = training_matrix(labelled)
    model = clf.train(
        x,
        y,
        label_sequences(labelled),
        seed=seed,
        version=version,
        sources=[Path(s).name for s in sources],
    )
    folder = clf.save(model, output or clf.store_path(version))
    typer.echo(
        f"wrote {folder}: {len(y)} segments from {len(videos)} demos, training accuracy {model.manifest['training_accuracy']:.3f}"
    )


@classifier_app.command("show")
def show_classifier(
    folder: Annotated[Path | None, typer.Argument(help="classifier folder")] = None,
) -> None:
    """Print a stored classifier's manifest and its tree as rules."""
    from sklearn.tree import export_text

    from lfdc.compiler import classifier as clf

    model = clf.load(folder, sklearn=True)
    typer.echo(
        f"{model.id}: labels {', '.join(model.manifest['labels'])}; trained on {sum(model.manifest['training_counts'].values())} segments"
    )
    typer.echo(export_text(model.tree, feature_names=model.manifest["features"]))


def register(app: typer.Typer) -> None:
    app.command()(compile)
    app.add_typer(classifier_app, name="classifier")
