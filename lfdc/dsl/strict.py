"""Booleans and numbers do not stand in for each other in a file.

pydantic's lax mode reads ``timeout_s: true`` as 1.0 s and ``face_target: 1`` as true; in a
file either is a mistake. Before a document is validated, its plain data is walked beside
the model's annotations and every such value is reported at its own path, so the message
lands on the line like any other.
"""

from __future__ import annotations

import types
import typing
from collections.abc import Iterator
from typing import Annotated, Any

import pydantic

Loc = tuple[int | str, ...]


def _unwrap(annotation: Any) -> Any:
    while typing.get_origin(annotation) is Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _tag(model: type[pydantic.BaseModel]) -> str | None:
    field = model.model_fields.get("type")
    if field is None or typing.get_origin(field.annotation) is not typing.Literal:
        return None
    args = typing.get_args(field.annotation)
    return str(args[0]) if args else None


def _pick(members: tuple[Any, ...], value: Any) -> Any:
    """The one union member ``value`` can be checked against, or None (ambiguous)."""
    members = tuple(_unwrap(m) for m in members if m is not type(None))
    if value is None or not members:
        return None
    if len(members) == 1:
        return members[0]
    models = [m for m in members if isinstance(m, type) and issubclass(m, pydantic.BaseModel)]
    if models and len(models) == len(members) and isinstance(value, dict):
        tagged = [m for m in models if _tag(m) == value.get("type")]
        return tagged[0] if len(tagged) == 1 else None
    return None  # float | int | bool | str and the like: anything of those goes


def bool_problems(value: Any, annotation: Any, loc: Loc = ()) -> Iterator[tuple[Loc, str]]:
    """(path, message) for each boolean given for a number and non-boolean for a boolean."""
    annotation = _unwrap(annotation)
    origin = typing.get_origin(annotation)
    if origin is typing.Union or origin is types.UnionType:
        picked = _pick(typing.get_args(annotation), value)
        if picked is not None:
            yield from bool_problems(value, picked, loc)
        return
    if annotation in (int, float):
        if isinstance(value, bool):
            yield loc, f"Input should be a number, not {str(value).lower()}"
    elif annotation is bool:
        if not isinstance(value, bool) and value is not None:
            yield loc, "Input should be true or false"
    elif isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
        if isinstance(value, dict):
            for key, item in value.items():
                field = annotation.model_fields.get(key)
                if field is not None:
                    yield from bool_problems(item, field.annotation, (*loc, key))
    elif origin in (list, tuple) and isinstance(value, list | tuple):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        if not args:
            return
        for i, item in enumerate(value):
            inner = args[0] if origin is list or len(args) == 1 else args[min(i, len(args) - 1)]
            yield from bool_problems(item, inner, (*loc, i))
    elif origin is dict and isinstance(value, dict):
        key_value = typing.get_args(annotation)
        if len(key_value) == 2:
            for key, item in value.items():
                yield from bool_problems(item, key_value[1], (*loc, key))
