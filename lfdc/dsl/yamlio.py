"""YAML files as typed models, with every problem reported at its line and column.

ruamel.yaml keeps the positions and comments of a document; pydantic checks it. This module
joins the two: a pydantic error location such as ``('segments', 3, 'goal', 'radius_m')`` is
walked down the ruamel tree to the node it names, so a message reads
``task.yaml:41:7: segments[3].goal.radius_m: ...``. Scene files, task files and profiles all
load through :func:`load_model`.
"""

from __future__ import annotations

import enum
import io
import os
import types
import typing
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import pydantic

from lfdc.dsl import limits
from lfdc.dsl.diagnostics import Diagnostic
from lfdc.dsl.strict import bool_problems
from lfdc.errors import FileFormatError
from lfdc.suggest import did_you_mean

if TYPE_CHECKING:  # ruamel is imported where a round trip needs it: `lfdc validate` does not
    from ruamel.yaml import YAML
    from ruamel.yaml.comments import CommentedMap

ModelT = TypeVar("ModelT", bound=pydantic.BaseModel)
Loc = tuple[int | str, ...]


def format_loc(loc: Iterable[int | str]) -> str:
    """``('segments', 3, 'skill')`` -> ``segments[3].skill``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def _yaml() -> YAML:
    from ruamel.yaml import YAML

    yaml = YAML(typ="rt")
    yaml.preserve_quotes = True
    yaml.indent(mapping=2, sequence=4, offset=2)
    yaml.width = 4096  # never re-wrap a user's lines on a round trip
    return yaml


def parse_yaml_text(text: str, filename: str, error_cls: type[FileFormatError]) -> Any:
    """Parse YAML text into ruamel's commented tree; syntax errors name their line."""
    from ruamel.yaml.error import MarkedYAMLError

    limits.check_yaml_limits(text, filename, error_cls)
    try:
        return _yaml().load(text)
    except MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        raise error_cls([Diagnostic(filename, line, col, "", f"YAML syntax: {problem}")]) from None
    except Exception as exc:  # ruamel raises a few unmarked errors (e.g. bad tags)
        raise error_cls([Diagnostic(filename, 1, 1, "", f"YAML syntax: {exc}")]) from None


def read_yaml(
    path: str | os.PathLike[str], error_cls: type[FileFormatError] = FileFormatError
) -> Any:
    """Read a YAML file into ruamel's commented tree (comments and positions kept)."""
    return parse_yaml_text(read_text(path, error_cls), str(path), error_cls)


def read_text(path: str | os.PathLike[str], error_cls: type[FileFormatError]) -> str:
    """A text file's contents; a missing, special, oversized or unreadable file is one
    ``error_cls`` line (see :func:`lfdc.dsl.limits.read_text`)."""
    return limits.read_text(path, error_cls)


def parse_yaml_fast(text: str, filename: str, error_cls: type[FileFormatError]) -> Any:
    """Parse YAML with libyaml into a node tree (positions, no comments).

    Ten times faster than the round-trip parser; used where nothing will be written back
    (``lfdc validate``). :func:`node_position` and :func:`to_plain` accept its result.
    """
    import yaml

    limits.check_yaml_limits(text, filename, error_cls)
    try:
        return yaml.compose(text, Loader=yaml.CSafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line, col = (mark.line + 1, mark.column + 1) if mark else (1, 1)
        problem = exc.problem or exc.context or "invalid YAML"
        raise error_cls([Diagnostic(filename, line, col, "", f"YAML syntax: {problem}")]) from None
    except yaml.YAMLError as exc:
        raise error_cls([Diagnostic(filename, 1, 1, "", f"YAML syntax: {exc}")]) from None


def _yaml_node_position(node: Any, loc: Sequence[int | str]) -> tuple[int, int]:
    import yaml

    mark = node.start_mark
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            match = next(((k, v) for k, v in node.value if k.value == part), None)
            if match is None:
                break
            mark, node = match[0].start_mark, match[1]
        elif (
            isinstance(node, yaml.SequenceNode)
            and isinstance(part, int)
            and 0 <= part < len(node.value)
        ):
            node = node.value[part]
            mark = node.start_mark
        else:
            break
    return mark.line + 1, mark.column + 1


_YAML_CONSTRUCTOR: Any = None


_STR_TAG = "tag:yaml.org,2002:str"  # most scalars of a task file: ids, labels, skills


def _yaml_node_to_plain(node: Any) -> Any:
    import yaml

    mapping, sequence = yaml.MappingNode, yaml.SequenceNode

    def plain(node: Any) -> Any:
        if node.tag == _STR_TAG and node.__class__ is yaml.ScalarNode:
            return node.value  # what SafeConstructor.construct_yaml_str returns, 20x faster
        if isinstance(node, mapping):
            return {str(plain(k)): plain(v) for k, v in node.value}
        if isinstance(node, sequence):
            return [plain(v) for v in node.value]
        return _scalar(node)

    return plain(node)


def _scalar(node: Any) -> Any:
    import yaml

    global _YAML_CONSTRUCTOR
    if _YAML_CONSTRUCTOR is None:
        _YAML_CONSTRUCTOR = yaml.constructor.SafeConstructor()
    try:
        return _YAML_CONSTRUCTOR.construct_object(node)
    except Exception as exc:  # PyYAML's constructors fail every which way on a bad scalar
        # An unknown tag (!!python/object), a 5,000-digit int, a bad !!binary or !!timestamp.
        problem = str(getattr(exc, "problem", None) or exc)
        if not isinstance(exc, yaml.YAMLError | ValueError):
            tag = str(node.tag).rsplit(":", 1)[-1]
            problem = f"cannot read {str(node.value)[:40]!r} as {tag}"
        raise _ScalarError(node.start_mark, problem) from None


class _ScalarError(Exception):
    """A scalar that cannot become a value, at its mark (turned into a Diagnostic)."""

    def __init__(self, mark: Any, problem: str) -> None:
        super().__init__(problem)
        self.mark = mark
        self.problem = problem


def node_position(doc: Any, loc: Sequence[int | str]) -> tuple[int, int]:
    """The 1-based (line, col) of the deepest node of ``doc`` that ``loc`` reaches.

    Keys are reported at the key, list items at the item; a path that leaves the document
    (a missing field) stops at the last node that exists. ``doc`` is a round-trip tree or a
    node tree from :func:`parse_yaml_fast`.
    """
    if hasattr(doc, "start_mark"):
        return _yaml_node_position(doc, loc)
    from ruamel.yaml.comments import CommentedMap, CommentedSeq

    line, col = 1, 1
    node = doc
    for part in loc:
        try:
            if isinstance(node, CommentedMap) and part in node:
                pos = node.lc.key(part)
            elif isinstance(node, CommentedSeq) and isinstance(part, int) and 0 <= part < len(node):
                pos = node.lc.item(part)
            else:
                break
        except (KeyError, IndexError, TypeError):  # a node added in memory has no position
            break
        line, col = pos[0] + 1, pos[1] + 1
        node = node[part]
    else:
        return line, col
    if isinstance(node, CommentedMap | CommentedSeq) and line == 1 and col == 1:
        line, col = node.lc.line + 1, node.lc.col + 1
    return line, col


# --- pydantic error locations -> YAML paths ----------------------------------------------


def _unwrap(annotation: Any) -> Any:
    while typing.get_origin(annotation) is typing.Annotated:
        annotation = typing.get_args(annotation)[0]
    return annotation


def _union_members(annotation: Any) -> tuple[Any, ...]:
    origin = typing.get_origin(annotation)
    if origin is typing.Union or origin is types.UnionType:
        return tuple(_unwrap(a) for a in typing.get_args(annotation))
    return (annotation,)


def _tag_of(model: type[pydantic.BaseModel]) -> str | None:
    field = model.model_fields.get("type")
    if field is None:
        return None
    args = typing.get_args(field.annotation)
    return args[0] if typing.get_origin(field.annotation) is typing.Literal and args else None


def _walk(model: Any, loc: Loc) -> tuple[Loc, Any]:
    """Follow ``loc`` through the model's annotations.

    Returns the YAML path (``loc`` with the union tags that pydantic inserts removed) and the
    model class whose fields the last key belongs to (for "did you mean" suggestions).
    """
    yaml_path: list[int | str] = []
    current: Any = model
    owner: Any = model if isinstance(model, type) else None
    rest = list(loc)
    while rest:
        part = rest[0]
        members = _union_members(_unwrap(current))
        models = [m for m in members if isinstance(m, type) and issubclass(m, pydantic.BaseModel)]
        if len(members) > 1 and isinstance(part, str):
            tagged = [m for m in models if _tag_of(m) == part]
            if tagged and not any(part in m.model_fields for m in models):
                current = tagged[0]
                rest.pop(0)
                continue
        if len(models) == 1 and len(members) > 1 and members != (models[0],):
            current = models[0]  # Optional[Model]
        origin = typing.get_origin(current)
        if isinstance(current, type) and issubclass(current, pydantic.BaseModel):
            owner = current
            field = current.model_fields.get(str(part))
            yaml_path.append(part)
            rest.pop(0)
            current = field.annotation if field else None
        elif origin in (list, tuple, Sequence) and isinstance(part, int):
            args = typing.get_args(current)
            yaml_path.append(part)
            rest.pop(0)
            current = args[0] if args else None
        elif origin is dict:
            args = typing.get_args(current)
            yaml_path.append(part)
            rest.pop(0)
            current = args[1] if len(args) == 2 else None
        else:
            yaml_path.extend(rest)
            break
    return tuple(yaml_path), owner


def _message(err: Any, owner: Any, key: int | str | None) -> str:
    kind = err["type"]
    if kind == "extra_forbidden":
        known = list(owner.model_fields) if owner is not None else []
        return f"unknown key '{key}'{did_you_mean(str(key), known)}"
    if kind == "missing":
        return "required field is missing"
    if kind == "union_tag_invalid":
        ctx = err.get("ctx", {})
        tags = [t.strip(" '") for t in str(ctx.get("expected_tags", "")).split(",")]
        tag = ctx.get("tag", "")
        return (
            f"unknown type '{tag}', expected one of {', '.join(tags)}{did_you_mean(str(tag), tags)}"
        )
    if kind == "union_tag_not_found":
        return f"missing the '{err.get('ctx', {}).get('discriminator', 'type').strip(chr(39))}' key"
    msg = str(err["msg"])
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, ") :]
    return msg


def diagnostics_from_validation(
    exc: pydantic.ValidationError, model: type[pydantic.BaseModel], doc: Any, filename: str
) -> list[Diagnostic]:
    """Turn every pydantic error into a positioned :class:`Diagnostic`."""
    out: list[Diagnostic] = []
    for err in exc.errors():
        loc: Loc = tuple(err["loc"])
        yaml_path, owner = _walk(model, loc)
        # For a missing key, point at the mapping that lacks it.
        at = yaml_path[:-1] if err["type"] == "missing" else yaml_path
        line, col = node_position(doc, at)
        key = yaml_path[-1] if yaml_path else None
        out.append(
            Diagnostic(filename, line, col, format_loc(yaml_path), _message(err, owner, key))
        )
    return sorted(set(out), key=lambda d: (d.line, d.col, d.field, d.message))


def load_model(
    path: str | os.PathLike[str],
    model: type[ModelT],
    error_cls: type[FileFormatError] = FileFormatError,
) -> tuple[ModelT, Any]:
    """Read and validate a YAML file; return the model and the ruamel document.

    Raises ``error_cls`` with every problem, each at its line and column.
    """
    doc = read_yaml(path, error_cls)
    return validate_document(doc, model, str(path), error_cls), doc


def validate_document(
    doc: Any, model: type[ModelT], filename: str, error_cls: type[FileFormatError] = FileFormatError
) -> ModelT:
    """Validate an already parsed document against ``model``."""
    if doc is None:
        raise error_cls([Diagnostic(filename, 1, 1, "", "file is empty")])
    try:
        plain = to_plain(doc)
    except _ScalarError as exc:
        line, col = exc.mark.line + 1, exc.mark.column + 1
        raise error_cls(
            [Diagnostic(filename, line, col, "", f"YAML value: {exc.problem}")]
        ) from None
    if not isinstance(plain, dict):
        raise error_cls([Diagnostic(filename, 1, 1, "", "top level must be a mapping")])
    strict = [
        Diagnostic(filename, *node_position(doc, loc), format_loc(loc), message)
        for loc, message in bool_problems(plain, model)
    ]
    try:
        result = model.model_validate(plain)
    except pydantic.ValidationError as exc:
        found = set(diagnostics_from_validation(exc, model, doc, filename)) | set(strict)
        raise error_cls(sorted(found, key=lambda d: (d.line, d.col, d.field, d.message))) from None
    if strict:
        raise error_cls(strict)
    return result


def to_plain(node: Any) -> Any:
    """ruamel's commented containers and scalars (or libyaml nodes) -> plain Python values."""
    if hasattr(node, "start_mark"):
        return _yaml_node_to_plain(node)
    if isinstance(node, dict):
        return {str(k): to_plain(v) for k, v in node.items()}
    if isinstance(node, list):
        return [to_plain(v) for v in node]
    if isinstance(node, bool) or node is None:
        return node
    if isinstance(node, int):
        return int(node)
    if isinstance(node, float):
        return float(node)
    if isinstance(node, str):
        return str(node)
    return node


# --- writing --------------------------------------------------------------------------------


def dump_yaml_text(data: Any, header: str | None = None) -> str:
    """Serialise a (commented) tree deterministically; ``header`` lines become comments."""
    buf = io.StringIO()
    if header:
        for line in header.splitlines():
            buf.write(f"# {line}\n" if line else "#\n")
    _yaml().dump(data, buf)
    return buf.getvalue()


def model_to_yaml_tree(model: pydantic.BaseModel) -> CommentedMap:
    """A model as a commented tree, in field order, defaults left out, for writing.

    Discriminator fields (``type``) and ``format_version`` are always written, default or
    not, so a goal reads back as the same kind of goal and a file says what it is.
    """
    return _to_commented(_plain_fields(model))


# Written even when default: a goal's discriminator, and the file's format version.
ALWAYS_WRITTEN = frozenset({"type", "format_version"})


def _plain_fields(value: Any) -> Any:
    if isinstance(value, pydantic.BaseModel):
        out: dict[str, Any] = {}
        for name, field in type(value).model_fields.items():
            item = getattr(value, name)
            is_default = not field.is_required() and item == field.get_default(
                call_default_factory=True
            )
            if is_default and name not in ALWAYS_WRITTEN:
                continue
            out[name] = _plain_fields(item)
        return out
    if isinstance(value, list | tuple):
        return [_plain_fields(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain_fields(v) for k, v in value.items()}
    if isinstance(value, enum.Enum):
        return value.value
    return value


def _to_commented(value: Any) -> Any:
    from ruamel.yaml.comments import CommentedMap, CommentedSeq

    if isinstance(value, dict):
        out = CommentedMap()
        for k, v in value.items():
            out[k] = _to_commented(v)
        return out
    if isinstance(value, list):
        seq = CommentedSeq(_to_commented(v) for v in value)
        if value and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            seq.fa.set_flow_style()
        return seq
    return value
