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


# What an annotation asks of a value, worked out once per annotation (a 5,000-segment file
# asks the same few annotations 100,000 times): (kind, detail).
_Plan = tuple[str, Any]
_PLANS: dict[int, tuple[Any, _Plan]] = {}


def _plan(annotation: Any) -> _Plan:
    cached = _PLANS.get(id(annotation))
    if cached is not None and cached[0] is annotation:
        return cached[1]
    plan = _make_plan(annotation)
    _PLANS[id(annotation)] = (annotation, plan)  # the annotation kept alive: its id stays its own
    return plan


def _make_plan(annotation: Any) -> _Plan:
    annotation = _unwrap(annotation)
    origin = typing.get_origin(annotation)
    if origin is typing.Union or origin is types.UnionType:
        members = tuple(_unwrap(m) for m in typing.get_args(annotation) if m is not type(None))
        if len(members) == 1:
            return _plan(members[0])
        models = [m for m in members if isinstance(m, type) and issubclass(m, pydantic.BaseModel)]
        if models and len(models) == len(members):
            return "union", [(_tag(m), m) for m in models]
        return "any", None  # float | int | bool | str and the like: anything of those goes
    if annotation in (int, float):
        return "number", None
    if annotation is bool:
        return "bool", None
    if isinstance(annotation, type) and issubclass(annotation, pydantic.BaseModel):
        return "model", annotation
    if origin in (list, tuple):
        args = [a for a in typing.get_args(annotation) if a is not Ellipsis]
        return ("seq", (origin, args)) if args else ("any", None)
    if origin is dict:
        key_value = typing.get_args(annotation)
        return ("dict", key_value[1]) if len(key_value) == 2 else ("any", None)
    return "any", None


def bool_problems(value: Any, annotation: Any, loc: Loc = ()) -> Iterator[tuple[Loc, str]]:
    """(path, message) for each boolean given for a number and non-boolean for a boolean."""
    kind, detail = _plan(annotation)
    if kind == "any" or value is None:
        return
    if kind == "number":
        if isinstance(value, bool):
            yield loc, f"Input should be a number, not {str(value).lower()}"
    elif kind == "bool":
        if not isinstance(value, bool):
            yield loc, "Input should be true or false"
    elif kind == "union":
        if isinstance(value, dict):  # the one member its 'type' names (ambiguous: none)
            named = [m for tag, m in detail if tag == value.get("type")]
            if len(named) == 1:
                yield from bool_problems(value, named[0], loc)
    elif kind == "model":
        if isinstance(value, dict):
            fields = detail.model_fields
            for key, item in value.items():
                field = fields.get(key)
                if field is not None:
                    yield from bool_problems(item, field.annotation, (*loc, key))
    elif kind == "seq" and isinstance(value, list | tuple):
        origin, args = detail
        for i, item in enumerate(value):
            inner = args[0] if origin is list or len(args) == 1 else args[min(i, len(args) - 1)]
            yield from bool_problems(item, inner, (*loc, i))
    elif kind == "dict" and isinstance(value, dict):
        for key, item in value.items():
            yield from bool_problems(item, detail, (*loc, key))
