"""``report.md`` and ``success_rates.png`` from a ``lfdc bench paper`` results document."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from lfdc.files import atomic_write_bytes, atomic_write_text


def pct(part: dict[str, Any]) -> str:
    """A method's or baseline's cell: its success rate, or why it did not run."""
    if part.get("status") != "ran":
        return f"cannot run yet: {part.get('reason', '')}"
    text = f"{100 * part['success_rate']:.0f} %"
    spread = part.get("spread")
    if spread:
        text += f" (seeds {100 * spread['min']:.0f}-{100 * spread['max']:.0f} %)"
    return text


def markdown(results: dict[str, Any]) -> str:
    """Both tables beside the paper's numbers, with what made them."""
    cfg = results["config"]
    lines = [
        "# The paper's tables, rerun by `lfdc bench paper`",
        "",
        f"Commit `{results['commit']}`, classifier `{results['classifier']}`, "
        f"{results['machine']['cpu_count']} cores ({results['machine']['platform']}), "
        f"{results['date_utc']}; {cfg['trials']} trials a row"
        + (" (**--quick**: tiny budgets, not the paper's)" if cfg["quick"] else "")
        + f"; sensing: {results['sensing']['mode']} ({results['sensing']['note']}).",
        f"Baseline: naive SAC, {len(cfg['baseline_train_seeds'])} training seeds, "
        f"{cfg['baseline_budget']['wall_budget_s']:.0f} s wall-clock budget each "
        f"(at most {cfg['baseline_budget']['max_steps']} env steps). {cfg['seed_derivation']}.",
        "",
        "## Table I: success rates",
        "",
        "| task | method | paper method | baseline | paper baseline |",
        "| --- | --- | --- | --- | --- |",
    ]
    for row in results["table_i"]:
        lines.append(
            f"| {row['label']} | {pct(row['method'])} | {100 * row['paper']['method']:.0f} % "
            f"| {pct(row['baseline'])} | {100 * row['paper']['baseline']:.0f} % |"
        )
    lines += [
        "",
        "## Table II: reward ablations of the learned skill",
        "",
        "| task | condition | ours | paper |",
        "| --- | --- | --- | --- |",
    ]
    for family, conditions in results["table_ii"].items():
        for name, part in conditions.items():
            lines.append(
                f"| {family} | {name} | {pct(part)} | {100 * part['paper_success_rate']:.0f} % |"
            )
    lines += ["", "![success rates](success_rates.png)", "", "## Replays", ""]
    lines += [f"- {family}: [{path}]({path})" for family, path in results["videos"].items()]
    curves = [
        (row["label"], learned)
        for row in results["table_i"]
        for part in ("method", "baseline")
        for run in [row[part], *row[part].get("seeds", [])]
        for learned in run.get("learned", [])
        if learned.get("curve_csv")
    ]
    curves += [
        (family, learned)
        for family, conditions in results["table_ii"].items()
        for name, cond in conditions.items()
        if name != "full"  # the method's, listed above
        for learned in cond.get("learned", [])
        if learned.get("curve_csv")
    ]
    if curves:
        lines += ["", "## Learning curves (train success against env steps and seconds)", ""]
        lines += [
            f"- {label}, {c['skill']} ({c['reward']} reward): [{c['curve_csv']}]({c['curve_csv']})"
            for label, c in curves
        ]
    lines += ["", f"Wall time of this run {results['wall_s']:.0f} s."]
    parts = results.get("parts")
    if parts and parts["resumed"]:
        made = ", ".join(f"`{c[:10]}` ({n})" for c, n in parts["commits"].items())
        lines.append(
            f"{parts['resumed']} of its {parts['count']} parts were resumed from earlier runs "
            f"(`--resume`); parts made at: {made}."
        )
    lines.append("")
    return "\n".join(lines)


def bar_chart(results: dict[str, Any], out: Path) -> Path:
    """Grouped bars: method, baseline and the paper's two, per Table I row (PNG)."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    rows = results["table_i"]

    def rate(part: dict[str, Any]) -> float:
        return 100 * part["success_rate"] if part.get("status") == "ran" else np.nan

    series = {
        "method": [rate(r["method"]) for r in rows],
        "paper method": [100 * r["paper"]["method"] for r in rows],
        "baseline": [rate(r["baseline"]) for r in rows],
        "paper baseline": [100 * r["paper"]["baseline"] for r in rows],
    }
    x = np.arange(len(rows))
    fig, ax = plt.subplots(figsize=(10, 4))
    width = 0.2
    for k, (name, values) in enumerate(series.items()):
        ax.bar(x + (k - 1.5) * width, values, width, label=name)
    ax.set_xticks(x, [r["label"].replace(" (", "\n(") for r in rows], fontsize=8)
    ax.set_ylabel("success rate (%)")
    ax.set_ylim(0, 105)
    ax.legend(fontsize=8, ncols=4)
    ax.set_title("Table I (missing bars: cannot run yet)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    atomic_write_bytes(out, buf.getvalue())
    return out


def write_report(results: dict[str, Any], folder: Path) -> Path:
    """Write ``report.md`` and its chart into ``folder``; return the report's path."""
    bar_chart(results, folder / "success_rates.png")
    atomic_write_text(folder / "report.md", markdown(results))
    return folder / "report.md"
