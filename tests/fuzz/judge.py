"""Run one bad input through the real CLI (in process) and judge what the command did.

A case passes when the command ends within its time bound without a traceback, with the
exit code its kind of input calls for (1 for a refused input, 2 for a usage error), every
input byte for byte as it was, and, when it fails, no output and no temporary file left
beside where an output would have gone.
"""

from __future__ import annotations

import hashlib
import os
import signal
import time
import traceback
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from typer.testing import CliRunner

from lfdc.cli import app
from lfdc.errors import FileFormatError, LfdcError

# As `lfdc` itself does (lfdc.cli.main): OpenCV and FFmpeg keep their warnings to themselves.
os.environ.setdefault("OPENCV_LOG_LEVEL", "OFF")
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

# refused: exit 1; usage: exit 2 naming ``option``; ok: exit 0; any: 0 or 1 (a random
# mutation may leave the input valid, or make a task that simply fails).
Expect = Literal["refused", "usage", "ok", "any"]
# Every case must end within this (the bound for a bad input): the benchmark's bound,
# measured alone on the machine.
CASE_LIMIT_S = 5.0
# The test suite's: a hang still shows, and a case slowed by a loaded machine (two test
# workers, other jobs) does not fail CI.
TEST_LIMIT_S = 20.0


@dataclass
class Case:
    """One command line with a bad input, and what must come of it."""

    kind: str  # the class of bad input, e.g. "task:ring_radius" or "yaml:billion_laughs"
    argv: list[str]
    expect: Expect
    inputs: list[Path] = field(default_factory=list)
    outputs: list[Path] = field(default_factory=list)
    option: str | None = None  # for "usage": the option the message must name

    @property
    def command(self) -> str:
        words = [a for a in self.argv[:2] if not a.startswith("-")]
        return " ".join(words[:2]) if words[:1] in (["sim"], ["demo"], ["skills"]) else words[0]


@dataclass
class Outcome:
    """What a case did."""

    case: Case
    exit_code: int
    seconds: float
    output: str
    traceback: str | None = None
    hung: bool = False
    inputs_changed: list[str] = field(default_factory=list)
    outputs_left: list[str] = field(default_factory=list)
    wrong_exit: bool = False
    accepted_invalid: bool = False
    # An error's message is one line (a file format error: one located line per problem).
    multi_line_message: bool = False

    @property
    def ok(self) -> bool:
        return not (
            self.traceback
            or self.hung
            or self.inputs_changed
            or self.outputs_left
            or self.wrong_exit
            or self.accepted_invalid
            or self.multi_line_message
        )

    def describe(self) -> str:
        problems = [
            name
            for name in (
                "traceback",
                "hung",
                "inputs_changed",
                "outputs_left",
                "wrong_exit",
                "accepted_invalid",
                "multi_line_message",
            )
            if getattr(self, name)
        ]
        detail = (self.traceback or self.output)[-1500:]
        return (
            f"{self.case.kind}: lfdc {' '.join(self.case.argv)} -> exit {self.exit_code} "
            f"in {self.seconds:.2f} s; {', '.join(problems)}\n{detail}"
        )


class _Hang(BaseException):
    """Raised in the command when it passes its time bound (BaseException: never swallowed)."""


@contextmanager
def _time_limit(seconds: float) -> Iterator[None]:
    def stop(signum: int, frame: object) -> None:
        raise _Hang()

    previous = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _fingerprint(path: Path) -> str:
    if path.is_symlink() or path.is_file():
        try:
            return hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else "link"
        except OSError:
            return "unreadable"
    if path.is_dir():
        return _tree(path)
    return "absent"


def _tree(folder: Path) -> str:
    """Every name below ``folder`` with its kind and contents (links are not followed, FIFOs
    and devices not opened): a skill store a command must leave as it was."""
    digest = hashlib.sha256()
    for root, dirs, files in os.walk(folder, followlinks=False):
        dirs.sort()
        for name in sorted(dirs + files):
            path = Path(root) / name
            if path.is_symlink():
                entry = "link:" + os.readlink(path)
            elif path.is_dir():
                entry = "dir"
            elif path.is_file():
                entry = hashlib.sha256(path.read_bytes()).hexdigest()
            else:
                entry = "special"
            digest.update(f"{path.relative_to(folder)}\0{entry}\n".encode())
    return "tree:" + digest.hexdigest()


def _folder_of(path: Path) -> Path:
    """The nearest existing folder at or above where ``path`` would be written."""
    folder = path.parent
    while not folder.is_dir() and folder != folder.parent:
        folder = folder.parent
    return folder


def run_case(case: Case, limit_s: float = TEST_LIMIT_S) -> Outcome:
    """Run ``case`` through the CLI and judge it."""
    inputs_before = {p: _fingerprint(p) for p in case.inputs}
    outputs_before = {p: _fingerprint(p) for p in case.outputs}
    folders = {_folder_of(p) for p in case.outputs}
    listing_before = {f: set(os.listdir(f)) for f in folders}
    runner = CliRunner()
    start = time.perf_counter()
    hung, tb, multi_line = False, None, False
    try:
        with _time_limit(limit_s):
            result = runner.invoke(app, case.argv, catch_exceptions=True)
        exit_code, output = result.exit_code, result.output
        exc = result.exception
        if isinstance(exc, _Hang):
            hung = True
        elif exc is not None and not isinstance(exc, SystemExit | LfdcError):
            tb = "".join(traceback.format_exception(exc))
        elif isinstance(exc, LfdcError):
            output += f"\nerror: {exc}"
            multi_line = not isinstance(exc, FileFormatError) and "\n" in str(exc).strip()
    except _Hang:
        exit_code, output, hung = -1, "", True
    seconds = time.perf_counter() - start
    out = Outcome(case, exit_code, seconds, output, tb, hung or seconds > limit_s)
    out.multi_line_message = multi_line
    out.inputs_changed = [str(p) for p, fp in inputs_before.items() if _fingerprint(p) != fp]
    if exit_code != 0:
        for p, fp in outputs_before.items():
            if _fingerprint(p) != fp and str(p) not in out.inputs_changed:
                out.outputs_left.append(str(p))
        for f, names in listing_before.items():
            now = set(os.listdir(f)) if f.is_dir() else set()
            out.outputs_left += [str(f / n) for n in sorted(now - names)]
    want = {"refused": {1}, "usage": {2}, "ok": {0}, "any": {0, 1}}[case.expect]
    out.wrong_exit = exit_code not in want and not (case.expect == "refused" and exit_code == 0)
    out.accepted_invalid = case.expect == "refused" and exit_code == 0
    if case.expect == "usage" and case.option and case.option not in output:
        out.wrong_exit = True
    return out
