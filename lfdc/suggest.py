"""The one "did you mean" of lfdc: a near miss of a known name, for error messages."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def close_match(word: str, options: Iterable[str]) -> str | None:
    """The option closest to ``word``, or None when nothing is close."""
    match = difflib.get_close_matches(word, list(options), n=1, cutoff=0.6)
    return match[0] if match else None


def did_you_mean(word: str, options: Iterable[str]) -> str:
    """A ``" (did you mean 'x'?)"`` hint, or an empty string when nothing is close."""
    match = close_match(word, options)
    return f" (did you mean '{match}'?)" if match else ""
