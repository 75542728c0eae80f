"""``lfdc sim``: make scene files and render scenes or recorded runs to video."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from lfdc.cli.options import MAX_VIEW_SECONDS, bounded_float, check_outputs, seed_option
from lfdc.errors import LfdcError
from lfdc.robot import MAX_ROBOTS

sim_app = typer.Typer(help="Scenes and the simulator.", no_args_is_help=True)


@sim_app.command("generate")
def generate(
    task: Annotated[str, typer.Argument(help="Task family, see 'lfdc demo list'.")],
    out: Annotated[
        Path, typer.Option("-o", "--out", help="Scene file to write (.yaml; folders created).")
    ],
    seed: Annotated[int, seed_option("Scene seed (any integer).")] = 0,
    robots: Annotated[int | None, typer.Option("--robots", min=1, max=MAX_ROBOTS)] = None,
) -> None:
    """Write a random scene of TASK (same seed, same scene)."""
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.scene import save_scene

    check_outputs([], [out])

    save_scene(generate_scene(task, seed, robots), out)
    typer.echo(f"wrote {out}")


@sim_app.command("view")
def view(
    scene_file: Annotated[Path, typer.Argument(help="Scene file (.yaml).")],
    out: Annotated[
        Path, typer.Option("-o", "--out", help="Video to write (.mp4; folders created).")
    ],
    seconds: Annotated[
        float,
        typer.Option(
            "--seconds",
            callback=bounded_float(0.0, MAX_VIEW_SECONDS),
            help=f"Simulated time with robots idle (0 to {MAX_VIEW_SECONDS:g} s).",
        ),
    ] = 3.0,
    demo: Annotated[
        bool, typer.Option("--demo", help="Drive the scene's task with its demonstrator.")
    ] = False,
    truth: Annotated[
        Path | None, typer.Option("--truth", help="Replay the poses of a .truth.json run.")
    ] = None,
    seed: Annotated[int, seed_option("Teleoperator seed for --demo (any integer).")] = 0,
) -> None:
    """Render a scene (idle, demonstrated, or replayed from a run's poses) to an mp4."""
    import numpy as np

    from lfdc.sim.camera import OverheadCamera
    from lfdc.sim.scene import load_scene
    from lfdc.sim.video import AtomicVideo
    from lfdc.sim.world import World, WorldState

    check_outputs([scene_file, truth], [out])
    if out.suffix.lower() != ".mp4":
        raise LfdcError(f"{out}: the video must be an .mp4 file")
    scene = load_scene(scene_file)
    cam = OverheadCamera(scene.camera, scene.table)
    writer = AtomicVideo(out, (scene.camera.width_px, scene.camera.height_px), scene.camera.fps)
    try:
        if truth is not None:
            from lfdc.sim.groundtruth import DemoGroundTruth

            run = DemoGroundTruth.load(truth)
            base = World(scene).state()
            if [r.id for r in run.robots] != list(base.robot_ids) or [
                o.id for o in run.objects
            ] != [o.id for o in base.objects]:
                raise LfdcError(f"{truth}: its robots and objects are not those of {scene_file}")
            for k in range(run.frame_count):
                rp = np.array([[r.x[k], r.y[k], r.theta[k]] for r in run.robots]).reshape(-1, 3)
                op = np.array([[o.x[k], o.y[k], o.theta[k]] for o in run.objects]).reshape(-1, 3)
                vis = tuple(o.visible[k] for o in run.objects)
                state = WorldState(
                    k / run.fps, base.robot_ids, rp, base.robot_sizes_m, base.marker_sides_m,
                    base.objects, op, vis, base.zones,
                )  # fmt: skip
                writer.write(cam.render(state))
        elif demo:
            from lfdc.sim.demonstrators.record import run_demo

            def write(state: WorldState) -> None:
                writer.write(cam.render(state))

            run_demo(scene, seed, write)
        else:
            world = World(scene)
            per_frame = max(1, round(1.0 / (scene.camera.fps * world.dt)))
            for _ in range(max(1, round(seconds * scene.camera.fps))):
                writer.write(cam.render(world.state()))
                world.step(per_frame)
        writer.commit()
    except BaseException:
        writer.abort()
        raise
    typer.echo(f"wrote {out} ({writer.frames} frames)")


def register(app: typer.Typer) -> None:
    """Add the ``sim`` command group to the ``lfdc`` app."""
    app.add_typer(sim_app, name="sim")
