"""What a check says about a file: a located problem (``file:line:col: field: message``) and
a semantic problem located by its path into the task file, before it is placed at a line."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

Loc = tuple[int | str, ...]


@dataclass(frozen=True)
class Diagnostic:
    """One problem in a file, at a 1-based line and column."""

    file: str
    line: int
    col: int
    field: str
    message: str

    def __str__(self) -> str:
        field = f" {self.field}:" if self.field else ""
        return f"{self.file}:{self.line}:{self.col}:{field} {self.message}"

    def as_dict(self) -> dict[str, Any]:
        return {
            "file": self.file,
            "line": self.line,
            "col": self.col,
            "field": self.field,
            "message": self.message,
        }


@dataclass(frozen=True)
class Problem:
    """A semantic problem at ``loc`` (a pydantic-style path) in the task file."""

    loc: Loc
    message: str


__all__ = ["Diagnostic", "Loc", "Problem"]
