"""Success rates with camera sensing, under each fault, beside state sensing; sensing cost
(writes bench/results/sensing.json).

Rows: intruder attack 3 and 5 robots, leader follower 3 and 4 robots, run from the example
task files, each ``lfdc eval``-style (trial i on scene seed ``seed + i``): camera sensing
with the default effects and no fault (``--trials``, 30), state sensing (``--trials``), and
camera sensing under each fault kind (``--fault-trials``; faults are drawn per trial from
the scene seed, :mod:`lfdc.sim.faults`). Targets (issue 19): camera intruder 3 and 5 robots
>= 97 %, leader follower 100 %. With ``--skills DIR`` (a store holding learned transport and
rotate skills, e.g. made by ``lfdc learn``) the transport and rotate rows run too, judged
against their own state-sensing rate (target: within 5 points), and under each fault kind;
``--contact-only`` runs just those and puts them into the existing results file.

Intruder rows are also run with ``variants`` (a moving intruder in half the scenes, see
:func:`lfdc.sim.families.intruder_attack.moving_intruder`), split into moving and still.

Sensing cost: one 5-robot intruder trial with each sensor in this process; the camera's
render and track times per control tick, and the executor's whole tick, as a ratio against
the state-sensing tick of the same run.

Run: ``python bench/bench_sensing.py [--trials 30] [--fault-trials 10] [--seed 1000]``
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from machine import provenance, utc_now, write_results

from lfdc.dsl.taskfile import load_task
from lfdc.files import atomic_write_text
from lfdc.runtime.evaluate import SEED_DERIVATION, evaluate
from lfdc.sim.faults import FAULT_STREAM
from lfdc.sim.scene import FAULT_KINDS

ROOT = Path(__file__).resolve().parents[1]
OUT = Path(__file__).parent / "results" / "sensing.json"
CASES = [("intruder_attack", 3, 0.97), ("intruder_attack", 5, 0.97)]
CASES += [("leader_follower", 3, 1.0), ("leader_follower", 4, 1.0)]
CONTACT_CASES = [("object_transport", None), ("object_rotate", None)]
CONTACT_MAX_GAP = 0.05  # camera within 5 points of state sensing
COST_SEED = 1000
COST_TARGET_MS = 5.0


class _TimedSensor:
    """Wraps a sensor and times each call (the camera's render and track separately)."""

    def __init__(self, sensor: object) -> None:
        self.inner = sensor
        self.kind = sensor.kind  # type: ignore[attr-defined]
        self.motion_eps_m = sensor.motion_eps_m  # type: ignore[attr-defined]
        self.sense_s: list[float] = []
        self.render_s: list[float] = []
        camera = getattr(sensor, "camera", None)
        if camera is not None:
            render = camera.render

            def timed_render(state: object) -> object:
                t0 = time.perf_counter()
                out = render(state)
                self.render_s.append(time.perf_counter() - t0)
                return out

            camera.render = timed_render

    def sense(self, world: object) -> object:
        t0 = time.perf_counter()
        out = self.inner.sense(world)  # type: ignore[attr-defined]
        self.sense_s.append(time.perf_counter() - t0)
        return out


def sensing_cost() -> dict:
    """Per-tick cost of each sensor on one 5-robot intruder scene, in one process."""
    from lfdc.runtime.camera_sensing import make_sensor
    from lfdc.runtime.executor import Executor, ExecutorConfig
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.world import World

    task = load_task(ROOT / "examples" / "intruder_attack.yaml").task
    out: dict = {"scene": f"intruder_attack seed {COST_SEED}, 5 robots"}
    for kind in ("state", "camera", "state", "camera"):  # second pass: warm caches
        scene = generate_scene("intruder_attack", COST_SEED, 5)
        world = World(scene)
        config = ExecutorConfig()
        sensor = _TimedSensor(make_sensor(kind, scene, config.control_every * world.dt))
        ex = Executor(task, world, config=config, sensor=sensor)  # type: ignore[arg-type]
        t0 = time.perf_counter()
        result = ex.run(raise_on_failure=False)
        wall = time.perf_counter() - t0
        row = {
            "ticks": ex.ticks,
            "success": result.success,
            "tick_ms": round(1e3 * wall / max(ex.ticks, 1), 3),
            "sense_ms": round(1e3 * sum(sensor.sense_s) / len(sensor.sense_s), 3),
        }
        if sensor.render_s:
            row["render_ms"] = round(1e3 * sum(sensor.render_s) / len(sensor.render_s), 3)
            row["track_ms"] = round(row["sense_ms"] - row["render_ms"], 3)
        out[kind] = row
    out["camera_over_state_tick"] = round(out["camera"]["tick_ms"] / out["state"]["tick_ms"], 2)
    out["sensing_ms_per_tick"] = round(out["camera"]["sense_ms"] - out["state"]["sense_ms"], 3)
    out["target_ms"] = COST_TARGET_MS
    return out


def _row(
    family: str,
    n: int | None,
    sensing: str,
    faults: tuple,
    trials: int,
    seed: int,
    variants: bool,
    registry: object = None,
) -> dict:
    task = load_task(ROOT / "examples" / f"{family}.yaml").task
    r = evaluate(
        task,
        trials=trials,
        seed=seed,
        robots=n,
        sensing=sensing,
        faults=faults,
        variants=variants,
        registry=registry,
    )  # type: ignore[arg-type]
    failures = [
        {"scene_seed": t.scene_seed, "outcome": t.outcome, "reason": t.reason}
        for t in r.trials
        if t.outcome != "success"
    ]
    row = {
        "family": family,
        "robots": n,
        "sensing": sensing,
        "faults": list(faults),
        "variants": variants,
        "trials": trials,
        "successes": r.successes,
        "success_rate": round(r.success_rate, 4),
        "wall_s": round(r.wall_s, 1),
        "workers": r.workers,
        "failures": failures,
    }
    if variants:
        moving = [_moving(family, t.scene_seed, n) for t in r.trials]
        row["moving_trials"] = sum(moving)
        row["moving_successes"] = sum(
            m and t.outcome == "success" for m, t in zip(moving, r.trials, strict=True)
        )
    print(
        f"{family:16s} {n or '-'} {sensing:6s} {','.join(faults) or '-':6s} {'V' if variants else ' '} "
        f"{r.successes}/{trials} {r.wall_s:.1f} s",
        flush=True,
    )
    return row


def _moving(family: str, seed: int, n: int) -> bool:
    """Whether the evaluation variant gave this trial a moving intruder."""
    from lfdc.sim.generate import evaluation_scene

    scene = evaluation_scene(family, seed, n, variants=True)
    return any(o.kind == "intruder" and o.path is not None for o in scene.objects)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=30)
    parser.add_argument("--fault-trials", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--skills", type=Path, help="store with the learned contact skills")
    parser.add_argument("--contact-only", action="store_true", help="add contact rows only")
    args = parser.parse_args(argv)
    started = utc_now()
    contact = _contact_rows(args) if args.skills is not None else None
    if args.contact_only:
        if contact is None:
            parser.error("--contact-only needs --skills")
        doc = json.loads(args.out.read_text())
        doc.pop("not_run", None)
        doc["contact"] = contact
        atomic_write_text(args.out, json.dumps(doc, indent=2) + "\n")
        print(f"wrote the contact rows into {args.out}")
        return 0
    cost = sensing_cost()
    print(json.dumps(cost, indent=1), flush=True)
    rows = []
    for family, n, target in CASES:
        for sensing in ("camera", "state"):
            row = _row(family, n, sensing, (), args.trials, args.seed, False)
            row["target"] = target if sensing == "camera" else None
            rows.append(row)
        if family == "intruder_attack":  # the moving intruder in half the scenes
            for sensing in ("camera", "state"):
                rows.append(_row(family, n, sensing, (), args.trials, args.seed, True))
        for kind in FAULT_KINDS:
            rows.append(_row(family, n, "camera", (kind,), args.fault_trials, args.seed, False))
    walls: dict[str, float] = {"camera": 0.0, "state": 0.0}
    for row in rows:
        if not row["faults"] and not row["variants"]:
            walls[row["sensing"]] += row["wall_s"]
    doc = {
        "benchmark": "bench_sensing",
        "started_utc": started,
        "command": "python bench/bench_sensing.py " + " ".join(argv or sys.argv[1:]),
        "seed": args.seed,
        "seed_derivation": SEED_DERIVATION,
        "fault_derivation": f"each fault kind drawn from default_rng([scene seed, {FAULT_STREAM}, kind index])",
        "task_files": "examples/<family>.yaml",
        **(
            {"contact": contact}
            if contact is not None
            else {"not_run": "object_transport and object_rotate: no --skills store given"}
        ),
        "sensing_cost": cost,
        "camera_over_state_wall": round(walls["camera"] / max(walls["state"], 1e-9), 2),
        "rows": rows,
    }
    write_results(args.out, doc)
    print(f"wrote {args.out}")
    return 0


def _contact_rows(args: argparse.Namespace) -> dict:
    """Transport and rotate with the store's learned skills, camera and state sensing."""
    from lfdc.skills_lib.store import SkillStore, registry_with_store

    registry = registry_with_store(SkillStore(args.skills))
    rows = []
    for family, n in CONTACT_CASES:
        pair = {
            sensing: _row(family, n, sensing, (), args.trials, args.seed, False, registry)
            for sensing in ("camera", "state")
        }
        gap = pair["state"]["success_rate"] - pair["camera"]["success_rate"]
        pair["camera"]["target"] = f"within {CONTACT_MAX_GAP:.0%} of state sensing"
        pair["camera"]["met"] = gap <= CONTACT_MAX_GAP + 1e-9
        rows += [pair["camera"], pair["state"]]
        for kind in FAULT_KINDS:  # as the behaviour rows: camera sensing under each fault
            rows.append(
                _row(family, n, "camera", (kind,), args.fault_trials, args.seed, False, registry)
            )
    skills = [
        {"ref": s.ref, "files_sha256": s.manifest.files} for s in SkillStore(args.skills).list()
        if s.manifest.kind == "learned"
    ]  # fmt: skip
    return {
        **provenance(),  # the rows may be measured at another commit than the file's others
        "seed": args.seed,
        "skills": skills,
        "rows": rows,
    }


if __name__ == "__main__":
    raise SystemExit(main())
