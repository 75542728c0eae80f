"""Issue 17's suite-time line: the test suite as it was when the issue was filed, against
the same tests today, back to back on this machine (writes bench/results/suite_time.json).

The issue's measure is ``make test``'s time in pytest at commit ``--then`` (the suite it
saw: 490 tests) and today. The suite has since grown with every capability added, so both
are reported: today's whole suite, and today's run of the tests that existed then (by test
function name, each with its parameters as they are now).

Run: ``python bench/bench_suite_time.py [--then 7edfa72]`` (a few minutes: three suites).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from machine import write_results

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "suite_time.json"
SUMMARY = re.compile(r"(\d+) passed.* in ([0-9.]+)s")


# pytest on the node ids listed in a file (some ids hold spaces: no shell word-splitting).
RUN_LISTED = "import sys, pytest; sys.exit(pytest.main(open(sys.argv[1]).read().splitlines()))"


def _pytest(cwd: Path, nodes: list[str] | None = None) -> dict[str, float]:
    """One pytest run of the repo at ``cwd`` (its lfdc, its config), of ``nodes`` or of its
    whole suite: tests passed, pytest's seconds and the process's."""
    with tempfile.NamedTemporaryFile("w", suffix=".txt") as listed:
        command = [sys.executable, "-m", "pytest"]
        if nodes is not None:
            listed.write("\n".join(nodes) + "\n")
            listed.flush()
            command = [sys.executable, "-c", RUN_LISTED, listed.name]
        t0 = time.perf_counter()
        proc = subprocess.run(
            command, cwd=cwd, capture_output=True, text=True,
            env={**os.environ, "PYTHONPATH": str(cwd)},
        )  # fmt: skip
        wall = time.perf_counter() - t0
    found = SUMMARY.findall(proc.stdout)
    if proc.returncode != 0 or not found:
        raise SystemExit(f"pytest failed in {cwd} (exit {proc.returncode}):\n{proc.stdout[-3000:]}")
    passed, seconds = found[-1]
    return {"tests": int(passed), "pytest_s": float(seconds), "process_s": round(wall, 2)}


def _test_names(commit: str) -> set[str]:
    out = subprocess.run(
        ["git", "-C", str(ROOT), "grep", "-h", "-o", r"def test_[A-Za-z0-9_]*", commit, "--",
         "tests"], capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    return {word for word in out.split() if word.startswith("test_")}


def _node_ids_named(names: set[str]) -> list[str]:
    """Today's collected (CI-set) tests whose function existed then."""
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-n", "0", "-o", "addopts=",
         "-m", "not slow"], cwd=ROOT, capture_output=True, text=True, check=True,
    ).stdout  # fmt: skip
    nodes = [line for line in out.splitlines() if "::" in line]
    return [n for n in nodes if n.split("::")[-1].split("[")[0] in names]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--then", default="7edfa72", help="the commit the issue measured")
    args = ap.parse_args()
    then_commit = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", args.then], capture_output=True, text=True,
        check=True,
    ).stdout.strip()  # fmt: skip
    # Beside this checkout, as every checkout sits: tests read ../shared from there.
    with tempfile.TemporaryDirectory(
        prefix=".lfdc-suite-then-", dir=ROOT.parent, ignore_cleanup_errors=True
    ) as tmp:
        then_tree = Path(tmp)
        subprocess.run(
            ["git", "-C", str(ROOT), "worktree", "add", "--detach", str(then_tree), then_commit],
            check=True, capture_output=True,
        )  # fmt: skip
        try:
            then = _pytest(then_tree)
        finally:
            subprocess.run(
                ["git", "-C", str(ROOT), "worktree", "remove", "--force", str(then_tree)],
                check=False, capture_output=True,
            )  # fmt: skip
    nodes = _node_ids_named(_test_names(then_commit))
    if not nodes:
        raise SystemExit(f"no test of {then_commit[:10]} is in today's suite")
    same = _pytest(ROOT, nodes)
    today = _pytest(ROOT)
    results = {
        "what": "issue 17: make test's time in pytest then and now, back to back, each repo's "
        "own pytest config (then: one process; now: -n auto, 2 workers here)",
        "then": {"commit": then_commit, **then},
        "same_tests_today": {
            "selection": f"today's CI-set tests whose function existed at {then_commit[:10]}",
            **same,
        },
        "whole_suite_today": today,
        "same_tests_ratio": round(same["pytest_s"] / then["pytest_s"], 3),
        "whole_suite_ratio": round(today["pytest_s"] / then["pytest_s"], 3),
        "target_ratio": 0.6,
    }
    write_results(RESULTS, results)
    print(
        f"then {then['tests']} tests {then['pytest_s']:.1f} s; the same tests today "
        f"{same['pytest_s']:.1f} s ({results['same_tests_ratio']:.2f}x); whole suite today "
        f"{today['tests']} tests {today['pytest_s']:.1f} s ({results['whole_suite_ratio']:.2f}x)"
    )


if __name__ == "__main__":
    main()
