"""What every results file records about the machine it was measured on (and, through
:func:`provenance`, the commit and the classifier version): one place, in lfdc.bench_paper."""

from __future__ import annotations

from lfdc.bench_paper.provenance import machine_info, provenance, utc_now

__all__ = ["machine_info", "provenance", "utc_now"]
