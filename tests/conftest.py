"""Test-wide settings: property tests draw the same examples on every run (a seed, as
everything else here), unless HYPOTHESIS_PROFILE=explore asks for fresh ones."""

from __future__ import annotations

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
