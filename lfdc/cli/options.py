"""One rule for every command's numbers and outputs.

Seeds: any integer a user types is folded into numpy's seed range the same way in every
command (:func:`fold_seed`); a non-negative seed is used as typed, so existing seeds give
the same scenes. Durations and counts are finite and bounded; a refusal is a usage error
(exit 2) naming the option. Outputs: :func:`check_outputs` runs before any work, refusing an
output that is one of the command's inputs (or another of its outputs), an existing folder,
or a place that cannot be written; missing parent folders are created.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from lfdc.errors import OutputError

if TYPE_CHECKING:
    from lfdc.dsl.graph import TaskGraph
    from lfdc.skills_lib.registry import SkillRegistry

SkillsOption = Annotated[
    Path | None,
    typer.Option(
        "--skills", help="skill store (default: $LFDC_SKILLS, else the per-user data folder)"
    ),
]

# numpy's generators take any non-negative integer; a negative seed is taken as its
# 64-bit two's complement (-1 -> 2**64 - 1), the way C and numpy read a negative uint64.
SEED_MODULUS = 2**64
# Stable-Baselines3 and scikit-learn seed numpy's legacy generator: [0, 2**32).
LEGACY_SEED_MODULUS = 2**32
# Most trials one `lfdc eval` runs, demos one `lfdc demo record --count` records: ~a day.
MAX_TRIALS = 100_000
# Most worker processes: far past any machine lfdc runs on, below what exhausts a kernel.
MAX_WORKERS = 256
WorkersOption = Annotated[
    int | None,
    typer.Option("--workers", min=1, max=MAX_WORKERS, help="processes; default: one per core"),
]
# Longest scene `lfdc sim view` renders idle: an hour of video is ~100k frames.
MAX_VIEW_SECONDS = 3600.0
# Most SAC environment steps one `lfdc baseline train` takes: ~3 days on 2 cores.
MAX_TRAIN_STEPS = 100_000_000


def fold_seed(seed: int, modulus: int | None = None) -> int:
    """The generator seed of a typed seed.

    A seed the generator takes is used as typed (so existing seeds give the same scenes);
    any other integer is folded to ``seed mod 2**64`` (``modulus`` for a generator with a
    smaller range).
    """
    if seed >= 0 and (modulus is None or seed < modulus):
        return seed
    return seed % (modulus or SEED_MODULUS)


def seed_option(
    help: str = "seed (any integer; negatives fold to seed mod 2**64)",
    modulus: int | None = None,
) -> Any:
    """A ``--seed`` option that takes any integer and folds it (:func:`fold_seed`)."""

    def fold(value: int | None) -> int | None:
        return None if value is None else fold_seed(value, modulus)

    return typer.Option("--seed", help=help, callback=fold)


def ray_option() -> Any:
    """``--ray auto|ADDRESS`` (else ``$LFDC_RAY``): run the command's jobs on a Ray cluster."""
    return typer.Option(
        "--ray",
        metavar="auto|ADDRESS",
        envvar="LFDC_RAY",
        show_envvar=True,
        help="run on a Ray cluster: auto (this machine's `ray start`) or host:port",
    )


def bounded_float(lo: float, hi: float) -> Callable[[typer.CallbackParam, float], float]:
    """A callback refusing NaN, infinities and values outside [lo, hi] as a usage error."""

    def check(param: typer.CallbackParam, value: float) -> float:
        if value is not None and not (math.isfinite(value) and lo <= value <= hi):
            raise typer.BadParameter(f"{value} is not a finite number in [{lo:g}, {hi:g}]")
        return value

    return check


def check_outputs(
    inputs: Sequence[Path | None],
    outputs: Sequence[Path | None],
    *,
    folders: bool = False,
    within: Sequence[Path] = (),
) -> None:
    """Refuse, before any work, outputs that would destroy an input or cannot be written.

    ``folders``: the outputs are folders to write into (``demo record --count``), so an
    existing folder is fine there. ``within``: folders the command reads whole (a skill
    store); no output may land inside one.
    """
    ins = [p for p in inputs if p is not None]
    outs = [p for p in outputs if p is not None]
    for i, out in enumerate(outs):
        for folder in within:
            if _inside(out, folder):
                raise OutputError(
                    f"{out}: is inside {folder}, which this command reads; write it elsewhere"
                )
        for other in ins + outs[:i]:
            if _same(out, other):
                role = "an input" if other in ins else "another output"
                raise OutputError(
                    f"{out}: is {role} of this command ({other}); refusing to overwrite it"
                )
        if out.is_dir() and not folders:
            raise OutputError(f"{out}: is a folder; name a file to write")
        if out.exists() and not out.is_dir() and folders:
            raise OutputError(f"{out}: is a file; name a folder to write into")
        _check_parent(out)


def _same(a: Path, b: Path) -> bool:
    try:
        if a.exists() and b.exists():
            return os.path.samefile(a, b)
        return a.resolve() == b.resolve()
    except OSError:
        return False


def _inside(path: Path, folder: Path) -> bool:
    try:
        return path.resolve().is_relative_to(folder.resolve())
    except OSError:
        return False


def _check_parent(out: Path) -> None:
    """The nearest existing folder above ``out`` must be a writable folder."""
    parent = out.absolute().parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{out}: cannot write: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(f"{out}: cannot write: {parent} is not writable")


def task_registry(task: TaskGraph, skills_dir: Path | None) -> SkillRegistry:
    """The skills ``task`` is checked and run against: the apriori ones, plus the store's
    learned ones when the task names a skill they lack or a bare name (whose newest version
    may be stored). A task of apriori skills only never reads the store: validate stays fast."""
    from lfdc.skills_lib.registry import default_registry

    registry = default_registry()
    if all("@" in seg.skill and seg.skill in registry for seg in task.segments):
        return registry
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    return registry_with_store(SkillStore(skills_dir))
