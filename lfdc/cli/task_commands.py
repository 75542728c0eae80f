"""``lfdc validate``, ``lfdc schema`` and ``lfdc inspect``: commands on task files.

These must start fast (they are run by editors and pre-commit hooks), so nothing here
imports OpenCV, torch, casadi or pymunk.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from lfdc.cli.options import SkillsOption


def validate(
    task_file: Annotated[Path, typer.Argument(help="task file to check")],
    as_json: Annotated[bool, typer.Option("--json", help="print problems as JSON")] = False,
    skills_dir: SkillsOption = None,
) -> None:
    """Check a task file: schema, references, skills, time order, and the graph; say which
    version each skill named without one resolves to."""
    from lfdc.cli.options import task_registry
    from lfdc.dsl.checks import bare_skill_resolutions
    from lfdc.dsl.taskfile import load_task
    from lfdc.dsl.yamlio import Diagnostic
    from lfdc.errors import TaskFileError

    resolved: list[tuple[str, str, str]] = []
    try:
        doc = load_task(task_file)
    except TaskFileError as exc:
        problems: list[object] = list(exc.diagnostics)
    else:
        registry = task_registry(doc.task, skills_dir)
        problems = list(doc.problems(registry))
        resolved = bare_skill_resolutions(doc.task, registry)
    if as_json:
        records = [p.as_dict() if isinstance(p, Diagnostic) else {"message": p} for p in problems]
        resolutions = [{"segment": s, "skill": n, "resolves_to": r} for s, n, r in resolved]
        typer.echo(
            json.dumps(
                {
                    "file": str(task_file),
                    "ok": not problems,
                    "problems": records,
                    "resolved_skills": resolutions,
                },
                indent=2,
            )
        )
    else:
        for seg_id, name, ref in resolved:
            typer.echo(f"{seg_id}: skill '{name}' resolves to {ref}")
        for problem in problems:
            typer.echo(str(problem))
        if not problems:
            typer.echo(f"{task_file}: ok")
        else:
            typer.echo(
                f"{len(problems)} problem{'s' if len(problems) != 1 else ''} found", err=True
            )
    raise typer.Exit(1 if problems else 0)


def schema(
    output: Annotated[
        Path | None,
        typer.Option("-o", "--output", help="write here instead of stdout (folders created)"),
    ] = None,
) -> None:
    """Write the JSON Schema of task files (generated from the models)."""
    from lfdc.cli.options import check_outputs
    from lfdc.dsl.taskfile import task_schema_text
    from lfdc.files import atomic_write_text

    check_outputs([], [output])
    text = task_schema_text()
    if output is None:
        typer.echo(text, nl=False)
    else:
        atomic_write_text(output, text)
        typer.echo(f"wrote {output}")


def inspect(
    task_file: Annotated[Path, typer.Argument(help="task file to summarise")],
    graph: Annotated[
        Path | None,
        typer.Option("--graph", help="draw the segment graph to this PNG (folders created)"),
    ] = None,
) -> None:
    """Summarise a task file: roles, keypoints and segments, and optionally draw its graph."""
    from rich.console import Console

    from lfdc.cli.options import check_outputs
    from lfdc.dsl.summary import render_summary
    from lfdc.dsl.taskfile import load_task

    check_outputs([task_file], [graph])
    doc = load_task(task_file)
    render_summary(doc.task, Console())
    if graph is not None:
        from lfdc.dsl.drawing import draw_task_graph

        draw_task_graph(doc.task, graph)
        typer.echo(f"wrote {graph}")


def register(app: typer.Typer) -> None:
    app.command()(validate)
    app.command()(schema)
    app.command()(inspect)
