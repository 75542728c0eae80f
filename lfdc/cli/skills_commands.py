"""``lfdc skills``: list, show, remove, export and import the skills in a skill store.

Nothing here imports torch, OpenCV or SB3: a skill is described by its manifest, and its
files are checked by sha256 alone.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

if TYPE_CHECKING:
    from rich.table import Table

    from lfdc.skills_lib.store import SkillStore, StoredSkill

skills_app = typer.Typer(
    help="The skill library: stored, versioned skills (and those shipped with lfdc).",
    no_args_is_help=True,
)

SkillsDir = Annotated[
    Path | None,
    typer.Option(
        "--skills",
        help="Skill store folder (default: $LFDC_SKILLS, else ~/.local/share/lfdc/skills).",
        show_default=False,
    ),
]
AsJson = Annotated[bool, typer.Option("--json", help="Print JSON for tools.")]
# Metrics shown in the list table; the rest are in `lfdc skills show`.
LIST_METRICS = ("success_rate", "validation_accuracy", "training_accuracy")


def _store(skills: Path | None) -> SkillStore:
    from lfdc.skills_lib.store import SkillStore

    return SkillStore(skills)


def _robots(skill: StoredSkill) -> str:
    sig = skill.manifest.signature
    if skill.manifest.kind == "classifier":
        return "-"
    if sig.robots_max == sig.robots_min:
        return str(sig.robots_min)
    return f"{sig.robots_min}-{sig.robots_max if sig.robots_max is not None else 'any'}"


def _metric_summary(metrics: dict[str, Any]) -> str:
    shown = [f"{key} {metrics[key]:.3g}" for key in LIST_METRICS if _is_number(metrics.get(key))]
    return ", ".join(shown)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _record(skill: StoredSkill, newest: bool, problems: list[str]) -> dict[str, Any]:
    return {
        "ref": skill.ref,
        "name": skill.name,
        "version": skill.version,
        "kind": skill.manifest.kind,
        "read_only": skill.read_only,
        "newest": newest,
        "path": str(skill.path),
        "status": "damaged" if problems else "ok",
        "problems": problems,
        "description": skill.manifest.description,
        "signature": skill.manifest.signature.model_dump(mode="json"),
        "metrics": skill.manifest.metrics,
    }


def _list_table(store: SkillStore, records: list[dict[str, Any]], damaged: dict[str, str]) -> Table:
    from rich.table import Table

    table = Table(title=f"skills in {store.root} (and shipped with lfdc)")
    table.add_column("skill", no_wrap=True)
    for column in ("kind", "source", "goal types", "robots", "metrics", "status"):
        table.add_column(column, overflow="fold")
    several = {r["name"] for r in records if not r["newest"]}
    for rec in records:
        table.add_row(
            rec["ref"] + (" (newest)" if rec["newest"] and rec["name"] in several else ""),
            rec["kind"],
            "shipped" if rec["read_only"] else "store",
            ", ".join(rec["signature"]["goal_types"]) or "-",
            rec["robots"],
            _metric_summary(rec["metrics"]),
            "ok" if not rec["problems"] else f"[red]damaged[/red]: {rec['problems'][0]}",
        )
    for ref, problem in damaged.items():
        table.add_row(ref, "?", "store", "-", "-", "", f"[red]damaged[/red]: {problem}")
    return table


@skills_app.command("list")
def list_skills(skills: SkillsDir = None, as_json: AsJson = False) -> None:
    """List every skill (newest version marked), checking each one's files."""
    store = _store(skills)
    listed = store.list()
    newest = {s.name: s.version for s in listed}
    damaged = store.damaged()
    records = []
    for skill in listed:
        rec = _record(skill, newest[skill.name] == skill.version, store.problems(skill))
        records.append(rec | {"robots": _robots(skill)})
    if as_json:
        out = {
            "store": str(store.root),
            "skills": [{k: v for k, v in r.items() if k != "robots"} for r in records],
            "damaged": [{"ref": ref, "problem": why} for ref, why in damaged.items()],
        }
        typer.echo(json.dumps(out, indent=2))
    else:
        from rich.console import Console

        Console().print(_list_table(store, records, damaged))
    _refuse_damaged(store, damaged, records)


def _refuse_damaged(
    store: SkillStore, damaged: dict[str, str], records: list[dict[str, Any]]
) -> None:
    """After the listing, a store holding damaged skills is an error (exit 1), as in `lfdc run`."""
    from lfdc.skills_lib.manifest import SkillIntegrityError

    bad = damaged | {r["ref"]: r["problems"][0] for r in records if r["problems"]}
    if bad:
        ref = sorted(bad)[0]
        raise SkillIntegrityError(
            f"{store.root}: {len(bad)} damaged skill(s); {ref}: {bad[ref]} "
            f"(fix or delete {store.root / ref})"
        )


def _show_tables(skill: StoredSkill) -> list[Table]:
    from rich.table import Table

    m = skill.manifest
    about = Table(title=f"skill {skill.ref}", show_header=False)
    about.add_column("field")
    about.add_column("value", overflow="fold")
    rows = {
        "kind": m.kind + (" (shipped with lfdc, read-only)" if skill.read_only else ""),
        "path": str(skill.path),
        "description": m.description,
        "goal types": ", ".join(m.signature.goal_types) or "-",
        "robots": _robots(skill),
        "entity kinds": ", ".join(m.signature.entity_kinds or ["any"]),
        "roles": ", ".join(m.signature.roles) or "-",
        "observation": str(m.observation.shape) if m.observation else "-",
        "action": str(m.action.shape) if m.action else "-",
        "created": m.created_utc or "-",
        "libraries": ", ".join(f"{k} {v}" for k, v in sorted(m.library_versions.items())),
    }
    rows |= {f"metric {key}": json.dumps(value) for key, value in sorted(m.metrics.items())}
    for key, value in rows.items():
        about.add_row(key, value)
    tables = [about]
    if m.demos:
        demos = Table(title=f"demos ({len(m.demos)})")
        demos.add_column("path", overflow="fold")
        demos.add_column("sha256", overflow="fold")
        for demo in m.demos:
            demos.add_row(demo.path, demo.sha256)
        tables.append(demos)
    if m.files:
        files = Table(title=f"files ({len(m.files)}, sha256 checked)")
        for column in ("file", "bytes", "sha256"):
            files.add_column(column, overflow="fold")
        for rel, digest in m.files.items():
            files.add_row(rel, str((skill.path / rel).stat().st_size), digest)
        tables.append(files)
    return tables


@skills_app.command("show")
def show(
    ref: Annotated[str, typer.Argument(help="NAME@VERSION, or NAME for the newest.")],
    skills: SkillsDir = None,
    as_json: AsJson = False,
) -> None:
    """Show one skill's manifest after checking its files (a damaged one is refused)."""
    store = _store(skills)
    skill = store.get(ref)
    if as_json:
        out = {
            "ref": skill.ref,
            "requested": ref,
            "path": str(skill.path),
            "read_only": skill.read_only,
            "manifest": skill.manifest.model_dump(mode="json"),
        }
        typer.echo(json.dumps(out, indent=2))
        return
    from rich.console import Console

    console = Console()
    if skill.ref != ref:
        console.print(f"'{ref}' resolves to {skill.ref} (the newest)")
    for table in _show_tables(skill):
        console.print(table)


@skills_app.command("rm")
def remove(
    ref: Annotated[str, typer.Argument(help="NAME@VERSION to delete.")],
    skills: SkillsDir = None,
) -> None:
    """Delete one stored version (shipped skills cannot be removed)."""
    store = _store(skills)
    resolved = store.resolve(ref) if "@" in ref else ref
    store.remove(resolved)
    typer.echo(f"removed {resolved} from {store.root}")


@skills_app.command("export")
def export(
    ref: Annotated[str, typer.Argument(help="NAME@VERSION, or NAME for the newest.")],
    out: Annotated[Path, typer.Option("-o", "--out", help="Archive to write (.tar.gz).")],
    skills: SkillsDir = None,
) -> None:
    """Write a checked skill to a reproducible .tar.gz for `lfdc skills import` elsewhere.

    The archive may not be written inside the store; missing folders above it are created.
    """
    from lfdc.cli.options import check_outputs

    store = _store(skills)
    check_outputs([], [out], within=[store.root])
    skill = store.get(ref)
    store.export(skill.ref, out)
    typer.echo(f"wrote {out} ({skill.ref}, {len(skill.manifest.files)} files)")


@skills_app.command("import")
def import_skill(
    archive: Annotated[Path, typer.Argument(help="A .tar.gz written by `lfdc skills export`.")],
    skills: SkillsDir = None,
    new_version: Annotated[
        bool,
        typer.Option("--new-version", help="If its version is taken, store it as the next free."),
    ] = False,
) -> None:
    """Add an exported skill, checked file by file; an existing version is never overwritten."""
    store = _store(skills)
    before = set(store.folders())
    skill = store.import_(archive, new_version=new_version)
    if skill.ref in before:
        typer.echo(f"{skill.ref} is already in {store.root} (identical files); nothing written")
    else:
        typer.echo(f"imported {skill.ref} into {store.root}")


def register(app: typer.Typer) -> None:
    """Add the ``skills`` command group to the ``lfdc`` app."""
    app.add_typer(skills_app, name="skills")
