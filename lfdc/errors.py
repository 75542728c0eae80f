"""The one error root of lfdc.

Errors a user can cause derive from :class:`LfdcError`; the CLI prints their message and
exits non-zero. Anything else is a bug in lfdc and keeps its traceback.
"""

from __future__ import annotations

from collections.abc import Sequence


class LfdcError(Exception):
    """Root of every error a user can cause."""


class FileFormatError(LfdcError, ValueError):
    """A YAML file (task, scene, profile) could not be read or does not match its schema.

    ``diagnostics`` holds every problem found; each prints as
    ``file:line:col: field: message`` (positioned ones are ``lfdc.dsl.yamlio.Diagnostic``).
    """

    def __init__(self, diagnostics: Sequence[object]) -> None:
        self.diagnostics = list(diagnostics)
        super().__init__("\n".join(str(d) for d in self.diagnostics))


class TaskFileError(FileFormatError):
    """A task file is malformed or fails its checks."""


class SceneFileError(FileFormatError):
    """A scene file is malformed or describes an impossible scene."""


class UnknownSkillError(LfdcError, KeyError):
    """A skill id is not in the registry."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class OutputError(LfdcError, OSError):
    """An output cannot be written where asked (it is an input, a folder, or not writable)."""


class VideoError(LfdcError, OSError):
    """A video cannot be opened, decoded or written."""


class VisionError(LfdcError):
    """Pixels do not show what the compiler needs (markers, table corners)."""


class CompileError(LfdcError):
    """The video was tracked, but it shows no task the compiler can write down."""


class ClusterError(LfdcError):
    """Ray is missing, its cluster cannot be reached, or it lost a job past its retries."""


class PlanError(LfdcError):
    """A goal cannot be planned (infeasible formation, no free contact point)."""


class ExecutionError(LfdcError):
    """A task failed while running, after its retries."""
