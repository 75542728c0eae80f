#!/usr/bin/env bash
# The main job end to end on the built-in example, for both behaviour tasks of the paper:
# record a demonstration video, compile it, validate and inspect the task file, run it once
# on a scene the demo never showed (with a video of the run), then evaluate it on 30
# randomised scenes with the demo's robot count and with more robots.
# Usage: scripts/example.sh [OUT_DIR]
set -euo pipefail
out=${1:-runs/example}
here=$(cd "$(dirname "$0")/.." && pwd)
lfdc=${LFDC:-$here/.venv/bin/lfdc}
mkdir -p "$out"

for spec in "intruder_attack 3 5" "leader_follower 3 4"; do
  read -r task demo_robots more_robots <<<"$spec"
  echo "== $task: record a demonstration with $demo_robots robots"
  "$lfdc" demo record "$task" --robots "$demo_robots" --seed 1 -o "$out/$task.mp4"
  echo "== $task: compile it (pixels only)"
  "$lfdc" compile "$out/$task.mp4" -o "$out/$task.yaml" \
    --timeline "$out/$task.timeline.png" --debug-video "$out/$task.debug.mp4"
  "$lfdc" validate "$out/$task.yaml"
  "$lfdc" inspect "$out/$task.yaml" --graph "$out/$task.graph.png"
  echo "== $task: run once on a new scene with $more_robots robots"
  # A failed run is an outcome to report, not a reason to stop the example.
  "$lfdc" run "$out/$task.yaml" --seed 7 --robots "$more_robots" --record "$out/$task.run.mp4" --quiet \
    || echo "(this run failed; the evaluation below measures how often that happens)"
  for n in "$demo_robots" "$more_robots"; do
    echo "== $task: evaluate on 30 randomised scenes with $n robots"
    "$lfdc" eval "$out/$task.yaml" --trials 30 --seed 1000 --robots "$n" --json "$out/$task.eval_$n.json"
  done
done

echo "== results"
"$here/.venv/bin/python" - "$out" <<'PY'
import json, pathlib, sys
out = pathlib.Path(sys.argv[1])
rows = ["| task | robots | success rate |", "| --- | --- | --- |"]
for f in sorted(out.glob("*.eval_*.json")):
    r = json.loads(f.read_text())
    task, n = f.name.split(".eval_")[0], f.stem.split("_")[-1]
    rows.append(f"| {task} | {n} | {100 * r['success_rate']:.0f} % |")
table = "\n".join(rows)
(out / "results.md").write_text(table + "\n")
print(table)
print(f"wrote {out / 'results.md'}")
PY
