"""Run every benchmark (or those named) one after another; each writes bench/results/<name>.json.

python bench/run_all.py                 # all of them (tens of minutes on 2 cores)
python bench/run_all.py validate world  # only these
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ORDER = [
    "validate",
    "world",
    "vision",
    "planner",
    "executor",
    "compiler",
    "behaviour",
    "demonstrators",
    "sorting",
    "baseline",
    "fuzz",
]


def main() -> int:
    names = sys.argv[1:] or ORDER
    unknown = [n for n in names if not (HERE / f"bench_{n}.py").exists()]
    if unknown:
        print(f"unknown benchmark(s): {', '.join(unknown)}; known: {', '.join(ORDER)}")
        return 2
    failed = []
    for name in names:
        start = time.perf_counter()
        print(f"== bench_{name}", flush=True)
        code = subprocess.call([sys.executable, str(HERE / f"bench_{name}.py")])
        print(f"== bench_{name}: exit {code} in {time.perf_counter() - start:.0f} s", flush=True)
        if code:
            failed.append(name)
    if failed:
        print(f"failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
