"""The regression check: a rerun may not fall more than 10 points below committed results."""

from __future__ import annotations

from typing import Any

# Issue 21: CI fails when a success rate drops more than 10 percentage points.
MAX_DROP = 0.10


def success_rates(results: dict[str, Any]) -> dict[str, float]:
    """Every success rate that ran, keyed ``row/method``, ``row/baseline``, ``family/ablation``."""
    rates: dict[str, float] = {}
    for row in results["table_i"]:
        for part in ("method", "baseline"):
            if row[part].get("status") == "ran":
                rates[f"{row['key']}/{part}"] = row[part]["success_rate"]
    for family, conditions in results.get("table_ii", {}).items():
        for name, cond in conditions.items():
            if cond.get("status") == "ran":
                rates[f"{family}/{name}"] = cond["success_rate"]
    return rates


def regressions(
    new: dict[str, Any], committed: dict[str, Any], max_drop: float = MAX_DROP
) -> list[str]:
    """One line per rate that fell more than ``max_drop`` below, or that no longer ran."""
    now, before = success_rates(new), success_rates(committed)
    problems = []
    for key, old in sorted(before.items()):
        if key not in now:
            problems.append(f"{key}: ran in the committed results ({old:.0%}), not now")
        elif now[key] < old - max_drop - 1e-9:
            problems.append(f"{key}: {now[key]:.0%} < committed {old:.0%} - {max_drop:.0%}")
    return problems
