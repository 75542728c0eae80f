"""Reading a JSON file into a pydantic model with one located line for any problem.

JSON files lfdc reads (a skill's manifest, a demo's ground truth) come from disk like task
files do, so they get the same limits (regular files only, bounded size: see
:func:`lfdc.dsl.limits.read_text`) and one message, ``file: field: problem``, instead of
pydantic's multi-line report.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TypeVar

from pydantic import BaseModel, ValidationError

from lfdc.dsl.limits import read_text
from lfdc.errors import FileFormatError, LfdcError

Model = TypeVar("Model", bound=BaseModel)


class _Unreadable(FileFormatError):
    """What :func:`read_text` raises here, turned into the caller's error class."""


def validation_line(exc: ValidationError) -> str:
    """Pydantic's first problem as ``field: message`` (and how many more there are) on one line."""
    first = exc.errors()[0]
    where = ".".join(str(part) for part in first["loc"])
    more = exc.error_count() - 1
    text = f"{where}: {first['msg']}" if where else str(first["msg"])
    return text + (f" (and {more} more problem(s))" if more else "")


def load_json_model(
    model: type[Model],
    path: str | os.PathLike[str],
    error: Callable[[str], LfdcError] = LfdcError,
) -> Model:
    """``path`` parsed as ``model``; anything wrong is one ``error(message)`` naming the file.

    Strict: ``true`` is no number and ``"1"`` no integer, as in task files (``lfdc.dsl.strict``).
    """
    try:
        text = read_text(path, _Unreadable)
    except _Unreadable as exc:
        raise error(str(exc)) from None
    try:
        return model.model_validate_json(text, strict=True)
    except ValidationError as exc:
        raise error(f"{path}: {validation_line(exc)}") from None
