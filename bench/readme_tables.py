"""Write README.md's results tables from the files in bench/results (no figure by hand).

The tables go between ``<!-- results:begin -->`` and ``<!-- results:end -->``;
``--check`` exits 1 when README.md and the results files disagree (tests/test_bench_readme.py
runs the same comparison). Each row names its file and what the file records of where it
was made (commit, classifier); a file that records neither says so.

Run: ``python bench/readme_tables.py [--check]``
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
README = ROOT / "README.md"
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"
# The paper run shown in Table I: the full run when committed, else the --quick one.
PAPER_FILES = ("paper/results.json", "paper_quick.json")


def _load(name: str) -> dict[str, Any] | None:
    path = RESULTS / name
    return json.loads(path.read_text()) if path.exists() else None


def _made(d: dict[str, Any]) -> str:
    # A file with one row per task (bench_learn) records the commit in each row.
    rows = [v for v in d.values() if isinstance(v, dict)]
    commit = d.get("commit") or next((r["commit"] for r in rows if r.get("commit")), None)
    where = f"commit `{commit[:10]}`" if commit else "commit not recorded"
    classifier = d.get("classifier") or next(
        (r["classifier"] for r in rows if r.get("classifier")), None
    )
    return where + (f", classifier `{classifier}`" if classifier else "")


def _pct(x: float) -> str:
    return f"{100 * x:.1f} %"


def table_i() -> list[str]:
    """The paper's Table I from the newest ``lfdc bench paper`` results."""
    name = next((n for n in PAPER_FILES if (RESULTS / n).exists()), None)
    if name is None:
        return ["No `lfdc bench paper` results are committed yet."]
    d = _load(name)
    assert d is not None
    cfg = d["config"]
    quick = " with `--quick` (tiny baseline budgets, not the paper's)" if cfg["quick"] else ""
    lines = [
        f"Table I, `lfdc bench paper`{quick}: {cfg['trials']} trials a row, "
        f"{d['sensing']['mode']} sensing (the behaviour and sorting baselines act on the "
        f"simulator's state), `{name}`, "
        f"{_made(d)}, {d['machine']['cpu_count']} cores, {d['date_utc']}, "
        f"baseline {len(cfg['baseline_train_seeds'])} seeds x "
        f"{cfg['baseline_budget']['wall_budget_s']:.0f} s.",
        "",
        "| task | method | paper | naive-SAC baseline (seeds' range) | paper |",
        "| --- | --- | --- | --- | --- |",
    ]
    for row in d["table_i"]:
        cells = []
        for part in ("method", "baseline"):
            p = row[part]
            if p["status"] != "ran":
                cells.append(f"cannot run yet: {p['reason']}")
                continue
            spread = p.get("spread")
            extra = f" ({_pct(spread['min'])}-{_pct(spread['max'])})" if spread else ""
            cells.append(_pct(p["success_rate"]) + extra)
        lines.append(
            f"| {row['label']} | {cells[0]} | {100 * row['paper']['method']:.0f} % "
            f"| {cells[1]} | {100 * row['paper']['baseline']:.0f} % |"
        )
    return lines


def table_ii() -> list[str]:
    """The paper's Table II (reward ablations) from the same results, where it ran."""
    name = next((n for n in PAPER_FILES if (RESULTS / n).exists()), None)
    d = _load(name) if name else None
    if not d or not d.get("table_ii"):
        return []
    lines = [
        "Table II, same run: the contact skill learned with each reward, same budget and scenes.",
        "",
        "| task | reward | ours | paper |",
        "| --- | --- | --- | --- |",
    ]
    for family, conditions in d["table_ii"].items():
        for cond, p in conditions.items():
            ours = _pct(p["success_rate"]) if p["status"] == "ran" else f"not run: {p['reason']}"
            lines.append(f"| {family} | {cond} | {ours} | {100 * p['paper_success_rate']:.0f} % |")
    return lines


def _behaviour(d: dict[str, Any]) -> str:
    parts = [f"{c['family']} {c['robots']} robots {_pct(c['success_rate'])}" for c in d["cases"]]
    return f"{'; '.join(parts)} ({d['cases'][0]['trials']} trials each)"


def _baseline(d: dict[str, Any]) -> str:
    parts = [f"{c['family']} {c['robots']} robots {_pct(c['success_rate'])}" for c in d["cases"]]
    return f"{'; '.join(parts)}, {d['steps_per_case']} env steps a case, one seed"


def _validate(d: dict[str, Any]) -> str:
    a, b = d["segments_100"], d["segments_5000"]
    text = f"{a['median_s']:.2f} s for 100 segments, {b['median_s']:.2f} s for 5,000 (median)"
    bombs = d.get("yaml_bombs_refused")
    if bombs:
        slowest = max(bombs.items(), key=lambda kv: kv[1]["median_s"])
        text += (
            f"; {len(bombs)} YAML bombs each refused (a located error), slowest "
            f"{slowest[0]} {slowest[1]['median_s']:.2f} s, process start included"
        )
    return text


def _world(d: dict[str, Any]) -> str:
    parts = [
        f"{p['robots']} robots {p['control_loop_every_step_per_s'] / 1e3:.1f}k steps/s"
        for p in d["physics"]
    ]
    return "with the control loop every step: " + ", ".join(parts)


def _planner(d: dict[str, Any]) -> str:
    ring = d["ring"]
    return "ring of 3 / 5 / 10: " + " / ".join(
        f"{ring[k]['median_ms']:.1f}" for k in ("ring_3", "ring_5", "ring_10")
    ) + " ms median"  # fmt: skip


def _executor(d: dict[str, Any]) -> str:
    ms = [c["control_ms_per_tick"] for c in d["cases"]]
    rt = [c["real_time_factor"] for c in d["cases"]]
    return f"{min(ms):.2f}-{max(ms):.2f} ms a tick; trials {min(rt):.0f}-{max(rt):.0f}x real time"


def _vision(d: dict[str, Any]) -> str:
    cases = d["cases"]
    per_robot = min(c["robot_frames_tracked"] for c in cases.values())
    all_robots = min(c["frames_all_robots_tracked"] for c in cases.values())
    fps = [c["fps_median"] for c in cases.values()]
    worst = min(cases, key=lambda k: cases[k]["frames_all_robots_tracked"])
    return (
        f"{len(cases)} cases: robot RMS up to {max(c['robot_pos_rms_mm'] for c in cases.values()):.2f} mm, "
        f"{min(fps):.0f}-{max(fps):.0f} frames/s (median of runs); worst case `{worst}`: "
        f"{_pct(per_robot)} of robot-frames tracked, {_pct(all_robots)} of frames with every "
        "robot tracked" + _compile_vs_bare(d.get("compile_vs_bare_pass"))
    )


def _compile_vs_bare(v: dict[str, Any] | None) -> str:
    if not v:
        return ""
    return (
        f"; `lfdc compile` of a {v['frames']}-frame demo, process start to task file: median "
        f"{statistics.median(v['compile_end_to_end_s']):.2f} s, "
        f"{v['compile_over_bare_process_median']:.2f}x one bare OpenCV pass as a process "
        f"(decode and whole-frame ArUco, {statistics.median(v['bare_pass_process_s']):.2f} s; "
        "target 1x)"
    )


def _suite_time(d: dict[str, Any]) -> str:
    then, same, today = d["then"], d["same_tests_today"], d["whole_suite_today"]
    return (
        f"the suite at `{then['commit'][:7]}` ({then['tests']} tests) {then['pytest_s']:.0f} s "
        f"in pytest; the same tests today {same['pytest_s']:.0f} s "
        f"({d['same_tests_ratio']:.2f}x, target {d['target_ratio']}x); today's whole suite "
        f"({today['tests']} tests) {today['pytest_s']:.0f} s, back to back"
    )


def _compiler(d: dict[str, Any]) -> str:
    parts = []
    for cam in ("default_effects", "heavy_effects", "heavy_effects_with_hand"):
        c = d[cam]
        parts.append(
            f"{cam.replace('_', ' ')}: keypoint F1 {c['keypoint_f1_all_types']:.3f} "
            f"(object-robot {c['keypoint_f1']:.3f}), physics-contact F1 "
            f"{c['physics_contact_f1']:.2f}, labels {_pct(c['segment_label_accuracy'])}, "
            f"{_pct(c['robot_frames_tracked'])} robot-frames tracked"
        )
    return f"{d['default_effects']['demos']} demos from seed {d['first_seed']}: " + "; ".join(parts)


def _perf(d: dict[str, Any]) -> str:
    sim = ", ".join(
        f"{k.split('_')[1]} robots {v['median'] / 1e3:.0f}k" for k, v in d["simulator"].items()
        if k.startswith("robots_")
    )  # fmt: skip
    c = d["compile"]
    return (
        f"compile {c['frames_per_s']:.0f} frames/s ({c['times_real_time']:.1f}x real time); "
        f"simulator steps/s {sim}; ring planner 3/5/10 "
        + "/".join(f"{d['ring_planner'][f'ring_{n}_ms']['median']:.1f}" for n in (3, 5, 10))
        + f" ms; SAC {d['sac']['median']:.0f} env steps/s; sensing cost and minutes to "
        "target: not measured yet"
    )


def _fuzz(d: dict[str, Any]) -> str:
    c = d["counts"]
    return (
        f"{d['generated_inputs']:,} generated bad inputs, {d['command_runs']:,} command runs: "
        f"{c['tracebacks']} tracebacks, {c['hangs']} hangs (slowest case {d['slowest_case_s']:.1f} s, "
        f"bound {d['case_limit_s']:.0f} s), {c['inputs_changed']} inputs changed, "
        f"{c['outputs_left_after_error']} outputs left after an error, {c['invalid_accepted']} "
        f"invalid inputs accepted; {d['wall_s']:.0f} s"
    )


def _sensing(d: dict[str, Any]) -> str:
    """Each plain row (no fault, no moving-intruder variant) under camera and state sensing."""
    by: dict[tuple[str, int], dict[str, str]] = {}
    for row in d["rows"]:
        if row["faults"] or row["variants"]:
            continue
        key = (row["family"], row["robots"])
        by.setdefault(key, {})[row["sensing"]] = f"{_pct(row['success_rate'])} of {row['trials']}"
    parts = [
        f"{family} {robots} robots: camera {s.get('camera', '-')}, state {s.get('state', '-')}"
        for (family, robots), s in by.items()
    ]
    for row in d.get("contact", {}).get("rows", []):
        fault = f", {'+'.join(row['faults'])} fault" if row["faults"] else ""
        parts.append(
            f"{row['family']} ({row['sensing']}{fault}, learned skill): "
            f"{_pct(row['success_rate'])} of {row['trials']}"
        )
    cost = d["sensing_cost"]
    return "; ".join(parts) + (
        f"; sensing {cost['sensing_ms_per_tick']:.1f} ms a tick for 5 robots "
        f"({cost['camera_over_state_tick']:.1f}x a state tick; target {cost['target_ms']:.0f} ms)"
    )


def _demonstrators(d: dict[str, Any]) -> str:
    return "; ".join(
        f"{f['family']} {f['successes']}/{f['runs']} ({_pct(f['success_rate'])}) on unseen seeds "
        f"{f['seeds']}" + (f", target {_pct(f['target'])}" if f.get("target") else "")
        for f in d["families"]
    )


def _sorting(d: dict[str, Any]) -> str:
    parts = []
    for case in d["cases"]:
        if case["ran"]:
            parts.append(
                f"{case['task']}: {case['successes']}/{case['trials']} "
                f"({_pct(case['success_rate'])}, {case.get('sensing', 'camera')} sensing, "
                f"scenes {case['seed']}-{case['seed'] + case['trials'] - 1}, "
                f"runs {', '.join(case['resolved'])})"
            )
        else:
            parts.append(f"{case['task']}: not run ({case['reason']})")
    skills = d.get("transport_skills") or {}
    described = "; ".join(
        f"{ref}: {s['description']}, {s['robots'][0]} robot(s), from {s['demos']} demos, "
        f"{s['metrics'].get('env_steps', '?')} env steps, policy kept from step "
        f"{s['metrics'].get('selected_at_env_steps', '?')}"
        for ref, s in skills.items()
    )
    return (
        "; ".join(parts)
        + (f"; {described}" if described else "")
        + (f"; store unchanged by the trials: {d['store_unchanged']}")
    )


def _learn(d: dict[str, Any]) -> str:
    """Each contact task: the prior alone and each reward's learned policy, same scenes."""
    parts = []
    for mode in ("transport", "rotate"):
        t = d.get(mode)
        if t is None:
            continue
        prior = t["prior_alone"]
        trials = prior["trials"]
        rewards = ", ".join(
            f"{name} {r['learned']['successes']}/{trials} ({r['train']['env_steps']} env steps, "
            f"policy kept from step {r['train']['selected_at_env_steps']})"
            for name, r in t["rewards"].items()
        )
        clf = t.get("goal_classifier", {}).get("validation", {}).get("all")
        seen = (
            f"; C(I) on unseen demos' frames: accuracy {_pct(clf['accuracy'])}, "
            f"false positives {_pct(clf['false_positive_rate'])}"
            if clf
            else ""
        )
        parts.append(
            f"{mode}, {t['budget_min']:g} min a reward, {t['demos_recorded']} demos, {trials} "
            f"trials from contact (seeds {t['trial_seeds'][0]}-{t['trial_seeds'][1]}): prior "
            f"alone {prior['successes']}/{trials}; learned: {rewards or 'none yet'}{seen}"
        )
    return "; ".join(parts)


def _ray(d: dict[str, Any]) -> str:
    m = d["median_wall_s"]
    return (
        f"{d['trials']} state-sensing intruder trials, median of {d['rounds']} interleaved "
        f"rounds: pool {m['pool']:.1f} s, local Ray cluster cold {m['cold']:.1f} s "
        f"({d['ratio_cold']:.2f}x, connect {m['connect']:.1f} s of it), warm {m['warm']:.1f} s "
        f"({d['ratio_warm']:.2f}x); target {d['target_ratio']}x; trials identical: "
        f"{d['identical_trials']}"
    )


SUMMARIES: tuple[tuple[str, str, Callable[[dict[str, Any]], str]], ...] = (
    ("behaviour tasks from one 3-robot demo (`bench_behaviour`)", "behaviour.json", _behaviour),
    ("naive-SAC baseline as first written (`bench_baseline`)", "baseline.json", _baseline),
    ("`lfdc validate` (`bench_validate`)", "validate.json", _validate),
    ("physics (`bench_world`)", "world.json", _world),
    ("planner (`bench_planner`)", "planner.json", _planner),
    ("executor (`bench_executor`)", "executor.json", _executor),
    ("vision tracking (`bench_vision`)", "vision.json", _vision),
    ("compiler against ground truth (`bench_compiler`)", "compiler.json", _compiler),
    ("compiler, second seed set", "compiler_seeds10900.json", _compiler),
    ("speeds (`lfdc bench perf`)", "perf.json", _perf),
    ("bad inputs through every reading command (`bench_fuzz`)", "fuzz.json", _fuzz),
    ("closed-loop sensing, default effects (`bench_sensing`)", "sensing.json", _sensing),
    ("scripted demonstrators (`bench_demonstrators`)", "demonstrators.json", _demonstrators),
    ("colour sorting, no training (`bench_sorting`)", "sorting.json", _sorting),
    ("learned contact skills, every reward (`bench_learn`)", "learn.json", _learn),
    ("Ray cluster against the process pool (`bench_ray`)", "ray.json", _ray),
    ("test suite then and now (`bench_suite_time`)", "suite_time.json", _suite_time),
)


def render() -> str:
    """The Markdown that belongs between the markers."""
    lines = [BEGIN, "<!-- generated by bench/readme_tables.py from bench/results: do not edit -->"]
    lines += [
        "",
        *table_i(),
        "",
        *([*t, ""] if (t := table_ii()) else []),
        "| benchmark | result | file, where made |",
        "| --- | --- | --- |",
    ]
    for title, name, summary in SUMMARIES:
        d = _load(name)
        if d is not None:
            lines.append(f"| {title} | {summary(d)} | `{name}`, {_made(d)} |")
    return "\n".join([*lines, "", END])


def current(readme: str) -> str:
    """The block between the markers in ``readme`` (markers included)."""
    start, end = readme.find(BEGIN), readme.find(END)
    if start < 0 or end < start:
        raise SystemExit(f"{README}: no {BEGIN} ... {END} block")
    return readme[start : end + len(END)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if README is out of date")
    args = parser.parse_args(argv)
    text = README.read_text()
    old, new = current(text), render()
    if args.check:
        if old != new:
            print(f"{README}: the results tables differ from bench/results; run {__file__}")
            return 1
        return 0
    README.write_text(text.replace(old, new))
    return 0


if __name__ == "__main__":
    sys.exit(main())
