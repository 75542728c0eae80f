"""Reading, checking, editing and writing task files.

A :class:`TaskDocument` keeps the ruamel tree next to the validated :class:`TaskGraph`, so a
programmatic edit (``doc.set(("segments", 2, "timeout_s"), 45.0)``) changes one value and
writes the file back with the user's comments and key order untouched.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lfdc.dsl.checks import check_task
from lfdc.dsl.graph import TaskGraph
from lfdc.dsl.yamlio import (
    Diagnostic,
    dump_yaml_text,
    format_loc,
    model_to_yaml_tree,
    node_position,
    parse_yaml_fast,
    parse_yaml_text,
    read_text,
    validate_document,
)
from lfdc.errors import TaskFileError
from lfdc.files import atomic_write_text
from lfdc.skills_lib.registry import SkillRegistry, default_registry

if TYPE_CHECKING:
    from ruamel.yaml.comments import CommentedMap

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


def semantic_diagnostics(
    filename: str, tree: Any, task: TaskGraph, registry: SkillRegistry | None = None
) -> list[Diagnostic]:
    """The semantic problems of ``task``, placed at their lines in ``tree``, in file order."""
    reg = registry if registry is not None else default_registry()
    found = []
    for problem in check_task(task, reg):
        line, col = node_position(tree, problem.loc)
        found.append(Diagnostic(filename, line, col, format_loc(problem.loc), problem.message))
    return sorted(found, key=lambda d: (d.line, d.col))


class TaskDocument:
    """A task file in memory: its validated model, and its text tree for edits.

    Reading goes through libyaml (fast, positioned); the round-trip tree that keeps the
    user's comments is parsed only when the document is edited or written.
    """

    def __init__(self, path: Path, text: str, nodes: Any, task: TaskGraph) -> None:
        self.path = path
        self.task = task
        self._text = text
        self._nodes = nodes
        self._tree: CommentedMap | None = None

    @property
    def tree(self) -> CommentedMap:
        """The round-trip tree (comments and key order kept)."""
        if self._tree is None:
            self._tree = parse_yaml_text(self._text, str(self.path), TaskFileError)
        return self._tree

    def problems(self, registry: SkillRegistry | None = None) -> list[Diagnostic]:
        """Every semantic problem, each at its line and column."""
        where = self._tree if self._tree is not None else self._nodes
        return semantic_diagnostics(str(self.path), where, self.task, registry)

    def set(self, loc: tuple[int | str, ...], value: Any) -> None:
        """Change one value in place and re-validate; comments elsewhere are kept."""
        node: Any = self.tree
        for part in loc[:-1]:
            node = node[part]
        key = loc[-1]
        existed = isinstance(node, list) or key in node
        old = node[key] if existed else None
        node[key] = value
        try:
            self.task = validate_document(self.tree, TaskGraph, str(self.path), TaskFileError)
        except TaskFileError:
            if existed:
                node[key] = old
            else:
                del node[key]
            raise

    def text(self) -> str:
        return dump_yaml_text(self.tree) if self._tree is not None else self._text

    def save(self, path: str | os.PathLike[str] | None = None) -> Path:
        target = Path(path) if path is not None else self.path
        atomic_write_text(target, self.text())
        return target


def load_task(path: str | os.PathLike[str]) -> TaskDocument:
    """Read and schema-check a task file; raises :class:`TaskFileError` with every problem."""
    return parse_task_text(read_text(path, TaskFileError), str(path))


def parse_task_text(text: str, filename: str = "<text>") -> TaskDocument:
    """As :func:`load_task`, from a string."""
    nodes = parse_yaml_fast(text, filename, TaskFileError)
    task = validate_document(nodes, TaskGraph, filename, TaskFileError)
    return TaskDocument(Path(filename), text, nodes, task)


def validate_task_file(
    path: str | os.PathLike[str], registry: SkillRegistry | None = None
) -> list[object]:
    """Schema and semantic problems of a task file (each prints as one line); empty when clean."""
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
    from ruamel.yaml.comments import CommentedSeq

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
