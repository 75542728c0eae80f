"""The ``lfdc`` command line.

Each command group lives in its own module and imports its heavy dependencies (OpenCV,
torch, casadi, pymunk) inside the command body, so that ``lfdc validate`` starts in a
fraction of a second. Errors a user can cause (:class:`~lfdc.errors.LfdcError`) are printed
as one clear message with a non-zero exit; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

import atexit
import gc
import os
import sys

import typer

from lfdc.errors import LfdcError

app = typer.Typer(
    name="lfdc",
    help="Teach a team of small mobile robots a task from one overhead video.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _register() -> None:
    from lfdc.cli import task_commands

    task_commands.register(app)
    for name in ("demo", "sim", "compile", "run", "baseline", "skills", "bench", "learn", "sweep"):
        try:
            module = __import__(f"lfdc.cli.{name}_commands", fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name != f"lfdc.cli.{name}_commands":
                raise
            continue
        module.register(app)


_register()


def main() -> None:
    """Console entry point: run the app, turning user errors into one-line messages."""
    # OpenCV and its FFmpeg would print their own warnings about a bad file; lfdc says it once.
    os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
    os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")
    # The interpreter's collections at exit walk every object the imports made, a fifth of
    # a second per command; frozen ones are skipped. Registered first, so it runs last:
    # after every other exit hook, and after every file has been written and closed.
    atexit.register(gc.freeze)
    try:
        app()  # click handles usage errors and exit codes (SystemExit)
    except LfdcError as exc:
        typer.echo(f"error: {exc}", err=True)
        sys.exit(1)
