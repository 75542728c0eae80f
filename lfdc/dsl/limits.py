"""Bounds on what lfdc reads, so a hostile or broken file costs a second, never a minute.

A YAML file is walked once as libyaml's event stream (iterative, no recursion) before any
parser builds a tree: nesting depth, collection lengths, alias count and the node count
once aliases are expanded (a "billion laughs" file is a few hundred bytes that expand to
10^9 nodes) are each refused as one located diagnostic. Files are read only when they are
regular files, and never past :data:`MAX_FILE_BYTES`.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from lfdc.errors import FileFormatError

# A 5,000-segment task file (bench_validate's largest) is about 2 MB: 8x room.
MAX_FILE_BYTES = 16 * 2**20
# lfdc's deepest file (a keypoint's features' vectors) nests 6 levels; room for hand edits.
MAX_DEPTH = 32
# Items of one list or keys of one mapping: 20x the largest benchmarked task's segments.
MAX_COLLECTION_ITEMS = 100_000
# lfdc writes no aliases; a hand-written file may share a few goals or poses.
MAX_ALIASES = 1_000
# Nodes once every alias is expanded: a 5,000-segment task file has about 150,000.
MAX_NODES = 2_000_000
# Nodes the aliases add, all together: a few shared goals or poses are tens of nodes; a
# "billion laughs" file reaches this after a handful of its thousands of aliases.
MAX_ALIAS_NODES = 100_000


def read_text(path: str | os.PathLike[str], error_cls: type[FileFormatError]) -> str:
    """A text file's contents; missing, special, oversized or unreadable is one ``error_cls``.

    A FIFO or a device (``/dev/zero``) would block or never end, so only regular files are
    opened, and reading stops one byte past :data:`MAX_FILE_BYTES`.
    """
    p = Path(path)
    try:
        info = p.stat()
    except FileNotFoundError:
        raise error_cls([f"{path}: no such file"]) from None
    except OSError as exc:
        raise error_cls([f"{path}: cannot read: {exc.strerror or exc}"]) from None
    if stat.S_ISDIR(info.st_mode):
        raise error_cls([f"{path}: is a folder, not a file"])
    if not stat.S_ISREG(info.st_mode):
        raise error_cls([f"{path}: not a regular file"])
    if info.st_size > MAX_FILE_BYTES:
        raise error_cls([_too_big(path)])
    try:
        with p.open("rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise error_cls([f"{path}: cannot read: {exc.strerror or exc}"]) from None
    if len(data) > MAX_FILE_BYTES:  # grew since stat
        raise error_cls([_too_big(path)])
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error_cls([f"{path}: not UTF-8 text (byte {exc.start})"]) from None


def _too_big(path: str | os.PathLike[str]) -> str:
    return f"{path}: larger than {MAX_FILE_BYTES // 2**20} MiB, the most lfdc reads"


@dataclass
class _Open:
    """A collection being read: its anchor, where it starts, its items and expanded size."""

    anchor: str | None
    mark: Any
    items: int = 0
    nodes: int = 1
    kids: list[int] = field(default_factory=list)


def check_yaml_limits(text: str, filename: str, error_cls: type[FileFormatError]) -> None:
    """Refuse YAML text past any limit of this module, at the line and column it is passed.

    Syntax errors are left to the parser that follows (it words them better).
    """
    import yaml

    from lfdc.dsl.diagnostics import Diagnostic

    if len(text.encode("utf-8", "surrogatepass")) > MAX_FILE_BYTES:
        raise error_cls([Diagnostic(filename, 1, 1, "", _too_big(filename).split(": ", 1)[1])])

    def fail(mark: Any, message: str) -> None:
        raise error_cls([Diagnostic(filename, mark.line + 1, mark.column + 1, "", message)])

    sizes: dict[str, int] = {}
    stack: list[_Open] = []
    aliases = alias_nodes = 0

    def add(event: Any, nodes: int, anchor: str | None) -> None:
        if anchor is not None:
            sizes[anchor] = nodes
        if not stack:
            return
        top = stack[-1]
        top.items += 1
        top.nodes += nodes
        if top.items > 2 * MAX_COLLECTION_ITEMS:  # a mapping's keys and values both count
            fail(top.mark, f"more than {MAX_COLLECTION_ITEMS:,} items in one list or mapping")
        if top.nodes > MAX_NODES:
            fail(event.start_mark, f"more than {MAX_NODES:,} nodes (the most lfdc reads)")

    scalar = yaml.ScalarEvent
    try:
        for event in yaml.parse(text, Loader=yaml.CSafeLoader):
            if event.__class__ is scalar:  # most events: counted inline (add() per scalar is slow)
                if event.anchor is not None:
                    sizes[event.anchor] = 1
                if stack:
                    top = stack[-1]
                    top.items += 1
                    top.nodes += 1
                    if top.items > 2 * MAX_COLLECTION_ITEMS:
                        fail(
                            top.mark,
                            f"more than {MAX_COLLECTION_ITEMS:,} items in one list or mapping",
                        )
                    if top.nodes > MAX_NODES:
                        fail(
                            event.start_mark, f"more than {MAX_NODES:,} nodes (the most lfdc reads)"
                        )
            elif isinstance(event, yaml.CollectionStartEvent):
                if len(stack) >= MAX_DEPTH:
                    fail(event.start_mark, f"nested deeper than {MAX_DEPTH} levels")
                stack.append(_Open(event.anchor, event.start_mark))
            elif isinstance(event, yaml.CollectionEndEvent):
                done = stack.pop()
                add(event, done.nodes, done.anchor)
            elif isinstance(event, yaml.AliasEvent):
                aliases += 1
                if aliases > MAX_ALIASES:
                    fail(event.start_mark, f"more than {MAX_ALIASES:,} aliases")
                if event.anchor not in sizes:
                    inside = any(o.anchor == event.anchor for o in stack)
                    what = "refers to a node that contains it" if inside else "is not defined"
                    fail(event.start_mark, f"alias '*{event.anchor}' {what}")
                alias_nodes += sizes[event.anchor]
                if alias_nodes > MAX_ALIAS_NODES:
                    fail(
                        event.start_mark,
                        f"aliases expand to more than {MAX_ALIAS_NODES:,} nodes "
                        "(the most lfdc reads; nested aliases multiply)",
                    )
                add(event, sizes[event.anchor], None)
    except yaml.YAMLError:
        return  # a syntax error: the parser proper reports it at its place
