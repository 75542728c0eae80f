"""Demo videos compiled once: the learner reads each demo twice (the replay buffer's
transitions and the goal classifier's frames) and every reward setting reads them again,
and one compile costs seconds to tens of seconds here. A cache folder keeps each video's
compile result by the video's sha256, so a rerun, a resumed run or another reward setting
reuses it; a torn or unreadable entry is compiled again.
"""

from __future__ import annotations

import pickle
from pathlib import Path
from typing import TYPE_CHECKING

from lfdc.files import atomic_write_bytes
from lfdc.skills_lib.manifest import sha256_file

if TYPE_CHECKING:
    from lfdc.compiler.compile import CompileResult

COMPILE_CACHE_FORMAT = 1  # bump when the compiler's result changes shape


def compile_demo(video: Path, cache_dir: Path | None = None) -> CompileResult:
    """The compiler's result for ``video`` (pixels only), from ``cache_dir`` when it has it."""
    from lfdc.compiler.compile import compile_video

    if cache_dir is None:
        return compile_video(video)
    entry = cache_dir / f"{sha256_file(video)[:32]}-{COMPILE_CACHE_FORMAT}.pkl"
    if entry.exists():
        try:
            with entry.open("rb") as fh:
                return pickle.load(fh)  # our own cache, written below
        except Exception:  # a torn or stale entry: compile again
            pass
    result = compile_video(video)
    cache_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(entry, pickle.dumps(result, protocol=pickle.HIGHEST_PROTOCOL))
    return result


def demo_video_files(demos_dir: Path) -> list[Path]:
    """The ``*.mp4`` demo videos in ``demos_dir``, sorted, without hidden files (a
    recorder's half-written temp file starts with a dot)."""
    return sorted(p for p in demos_dir.glob("*.mp4") if not p.name.startswith("."))


__all__ = ["COMPILE_CACHE_FORMAT", "compile_demo", "demo_video_files"]
