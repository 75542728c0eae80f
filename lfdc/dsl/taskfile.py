"""Reading, checking, editing and writing task files.

A :class:`TaskDocument` keeps the ruamel tree next to the validated :class:`TaskGraph`, so a
programmatic edit (``doc.set(("segments", 2, "timeout_s"), 45.0)``) changes one value and
writes the file back with the user's comments and key order untouched.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ruamel.yaml.comments import CommentedMap, CommentedSeq

from lfdc.dsl.checks import check_task
from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.yamlio import (
    Diagnostic,
    atomic_write_text,
    dump_yaml_text,
    format_loc,
    model_to_yaml_tree,
    node_position,
    parse_yaml_text,
    read_yaml,
    validate_document,
)
from lfdc.errors import TaskFileError
from lfdc.skills_lib.registry import SkillRegistry, default_registry

SCHEMA_PATH = Path(__file__).with_name("schema") / "task-v1.schema.json"
SCHEMA_COMMENT_PREFIX = "yaml-language-server: $schema="


def task_schema() -> dict[str, Any]:
    """The JSON Schema of task files, generated from the pydantic models."""
    schema = TaskGraph.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "lfdc task file, format version 1"
    return schema


def task_schema_text() -> str:
    return json.dumps(task_schema(), indent=2, sort_keys=True) + "\n"


def _positioned(filename: str, doc: Any, loc: tuple[int | str, ...], message: str) -> Diagnostic:
    line, col = node_position(doc, loc)
    return Diagnostic(filename, line, col, format_loc(loc), message)


@dataclass
class TaskDocument:
    """A task file in memory: its text tree (comments kept) and its validated model."""

    path: Path
    tree: CommentedMap
    task: TaskGraph

    def problems(self, registry: SkillRegistry | None = None) -> list[Diagnostic]:
        """Every semantic problem, each at its line and column."""
        reg = registry if registry is not None else default_registry()
        found = [
            _positioned(str(self.path), self.tree, p.loc, p.message)
            for p in check_task(self.task, reg)
        ]
        return sorted(found, key=lambda d: (d.line, d.col))

    def set(self, loc: tuple[int | str, ...], value: Any) -> None:
        """Change one value in place and re-validate; comments elsewhere are kept."""
        node: Any = self.tree
        for part in loc[:-1]:
            node = node[part]
        old = (
            node[loc[-1]]
            if (isinstance(node, dict) and loc[-1] in node) or isinstance(node, list)
            else None
        )
        node[loc[-1]] = value
        try:
            self.task = validate_document(self.tree, TaskGraph, str(self.path), TaskFileError)
        except TaskFileError:
            if old is None and isinstance(node, dict):
                del node[loc[-1]]
            else:
                node[loc[-1]] = old
            raise

    def text(self) -> str:
        return dump_yaml_text(self.tree)

    def save(self, path: str | os.PathLike[str] | None = None) -> Path:
        target = Path(path) if path is not None else self.path
        atomic_write_text(target, self.text())
        return target


def load_task(path: str | os.PathLike[str]) -> TaskDocument:
    """Read and schema-check a task file; raises :class:`TaskFileError` with every problem."""
    tree = read_yaml(path, TaskFileError)
    task = validate_document(tree, TaskGraph, str(path), TaskFileError)
    return TaskDocument(Path(path), tree, task)


def parse_task_text(text: str, filename: str = "<text>") -> TaskDocument:
    """As :func:`load_task`, from a string."""
    tree = parse_yaml_text(text, filename, TaskFileError)
    task = validate_document(tree, TaskGraph, filename, TaskFileError)
    return TaskDocument(Path(filename), tree, task)


def validate_task_file(
    path: str | os.PathLike[str], registry: SkillRegistry | None = None
) -> list[Diagnostic | str]:
    """Schema and semantic problems of a task file; empty when it is clean."""
    try:
        doc = load_task(path)
    except TaskFileError as exc:
        return list(exc.diagnostics)
    return list(doc.problems(registry))


def schema_reference(for_file: str | os.PathLike[str]) -> str:
    """The schema path as seen from the folder ``for_file`` will be written to."""
    folder = Path(for_file).resolve().parent
    try:
        return os.path.relpath(SCHEMA_PATH.resolve(), folder)
    except ValueError:  # another drive on Windows
        return SCHEMA_PATH.resolve().as_uri()


def task_to_tree(task: TaskGraph, segment_comments: dict[str, str] | None = None) -> CommentedMap:
    """A task as a commented tree; ``segment_comments`` maps segment id -> a comment line."""
    tree = model_to_yaml_tree(task)
    segments = tree.get("segments")
    if segment_comments and isinstance(segments, CommentedSeq):
        for i, seg in enumerate(segments):
            comment = segment_comments.get(seg.get("id", ""))
            if comment:
                segments.yaml_set_comment_before_after_key(i, before=comment, indent=2)
    return tree


def save_task(
    task: TaskGraph,
    path: str | os.PathLike[str],
    *,
    header: str | None = None,
    segment_comments: dict[str, str] | None = None,
) -> Path:
    """Write ``task`` atomically, starting with the schema line editors understand."""
    target = Path(path)
    lines = [SCHEMA_COMMENT_PREFIX + schema_reference(target)]
    if header:
        lines.extend(header.splitlines())
    text = dump_yaml_text(task_to_tree(task, segment_comments), header="\n".join(lines))
    # Never write a file that does not read back as the same task.
    reread = parse_task_text(text, str(target)).task
    if reread != task:
        raise AssertionError("task file does not round-trip; this is a bug in lfdc")
    atomic_write_text(target, text)
    return target
