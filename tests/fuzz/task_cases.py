"""Bad task files: targeted physical-sanity breaks, YAML bombs, and random mutations.

Each maker takes a ``random.Random`` (hypothesis hands one to the CI tests; the benchmark
seeds its own) and a folder to write into, and returns the cases that file makes: one per
command that reads it. Targeted breaks are invalid by construction (any command that
accepts one is a defect); random mutations may leave a file valid, so only their handling
is judged.
"""

from __future__ import annotations

import copy
import math
import random
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from tests.fuzz.judge import Case

HERE = Path(__file__).resolve().parent
BASE_TASK = (HERE / "base_task.yaml").read_text()
FAMILY_NAMES = ("intruder_attack", "leader_follower", "object_transport", "object_rotate")
TABLE_DIAGONAL_M = 1.0  # the 0.8 x 0.6 m table every family is generated on


def base_dict() -> dict[str, Any]:
    return yaml.safe_load(BASE_TASK)


def _huge(rng: random.Random) -> float:
    """A length no table top holds: past the diagonal, up to 1e308, or not finite."""
    return rng.choice(
        [
            math.inf,
            -math.inf,
            math.nan,
            1e308,
            100.0,
            10 ** rng.uniform(0.05, 300),
            TABLE_DIAGONAL_M * rng.uniform(1.01, 50),
        ]
    )


def _seg(t: dict[str, Any]) -> dict[str, Any]:
    return t["segments"][0]


def _role(t: dict[str, Any]) -> dict[str, Any]:
    return t["entities"]["roles"][0]


def _features(t: dict[str, Any]) -> list[dict[str, Any]]:
    return t["keypoints"][1]["features"]


def _ring_radius(t: dict[str, Any], rng: random.Random) -> None:
    _seg(t)["goal"]["radius_m"] = rng.choice([_huge(rng), rng.uniform(0.51, 0.99)])


def _goal_length(t: dict[str, Any], rng: random.Random) -> None:
    _seg(t)["goal"][rng.choice(["tolerance_m", "min_separation_m"])] = _huge(rng)


def _robot_count(t: dict[str, Any], rng: random.Random) -> None:
    value = rng.choice([11, 1000, 10**9, 10 ** rng.randint(2, 40), rng.randint(11, 10**6)])
    _role(t)["robots"] = (
        {rng.choice(["min", "max"]): value} if rng.random() < 0.5 else {"min": value}
    )


def _demo_robots(t: dict[str, Any], rng: random.Random) -> None:
    options = [
        [0, 0, 0],
        [-1],
        [0, 1, 1],
        [-rng.randint(1, 10**12)],
        [rng.randint(0, 30)] * rng.randint(2, 6),
    ]
    _role(t)["demo_robots"] = rng.choice(options)


def _homography(t: dict[str, Any], rng: random.Random) -> None:
    a, b = [rng.uniform(-1, 1) for _ in range(3)], [rng.uniform(-1, 1) for _ in range(3)]
    rank_one = [[x * y for y in b] for x in a]
    nan_entry = copy.deepcopy(t["source"]["homography"])
    nan_entry[rng.randint(0, 2)][rng.randint(0, 2)] = rng.choice([math.nan, math.inf])
    zero_row = copy.deepcopy(t["source"]["homography"])
    zero_row[rng.randint(0, 2)] = [0.0, 0.0, 0.0]
    t["source"]["homography"] = rng.choice([[[0.0] * 3] * 3, rank_one, nan_entry, zero_row])


def _image_size(t: dict[str, Any], rng: random.Random) -> None:
    w, h = rng.choice([(0, 0), (0, 480), (640, 0), (-rng.randint(1, 10**6), 480)])
    t["source"]["image_size"] = [w, h]


def _feature_nan(t: dict[str, Any], rng: random.Random) -> None:
    name = rng.choice(["object_rel_m", "robot_abs_m", "robot_rel_m", "object_abs_m"])
    _features(t)[0][name] = [rng.choice([math.nan, math.inf, -math.inf]), 0.1]


def _feature_robot(t: dict[str, Any], rng: random.Random) -> None:
    _features(t)[rng.randint(0, 1)]["robot"] = rng.choice([3, 7, 39, rng.randint(3, 10**9)])


def _feature_far(t: dict[str, Any], rng: random.Random) -> None:
    _features(t)[0]["robot_abs_m"] = [_huge(rng), 0.1]


def _empty_segment(t: dict[str, Any], rng: random.Random) -> None:
    """From a keypoint to itself, or to another keypoint at the same frame."""
    kp = rng.choice(t["keypoints"])
    _seg(t)["start"] = kp["id"]
    if rng.random() < 0.5:
        _seg(t)["end"] = kp["id"]
    else:
        twin = copy.deepcopy(kp) | {"id": f"{kp['id']}_twin"}
        t["keypoints"].append(twin)
        _seg(t)["end"] = twin["id"]


def _bool_for_number(t: dict[str, Any], rng: random.Random) -> None:
    value = rng.choice([True, False])
    where = rng.choice(["timeout", "radius", "frame", "time", "fps", "count"])
    if where == "timeout":
        _seg(t)["timeout_s"] = value
    elif where == "radius":
        _seg(t)["goal"]["radius_m"] = value
    elif where == "frame":
        t["keypoints"][2]["frame"] = value
    elif where == "time":
        t["keypoints"][2]["time_s"] = value
    elif where == "fps":
        t["source"]["fps"] = value
    else:
        _role(t)["robots"] = {"min": value}


def _number_for_bool(t: dict[str, Any], rng: random.Random) -> None:
    value = rng.choice([0, 1, 2, "yes", "true", "no", 0.5])
    if rng.random() < 0.5:
        _seg(t)["goal"]["face_target"] = value
    else:
        _features(t)[1]["robot_near"] = value


def _timeout(t: dict[str, Any], rng: random.Random) -> None:
    _seg(t)["timeout_s"] = rng.choice([math.inf, math.nan, 1e9, rng.uniform(601, 1e12)])


def _family(t: dict[str, Any], rng: random.Random) -> None:
    t["family"] = rng.choice([f for f in FAMILY_NAMES if f != "intruder_attack"])


def _frame_past_video(t: dict[str, Any], rng: random.Random) -> None:
    t["keypoints"][2]["frame"] = rng.randint(301, 10**9)
    t["keypoints"][2]["time_s"] = t["keypoints"][2]["frame"] / 30.0


# class -> breaker; every one makes a file no command may accept.
SANITY_BREAKS: dict[str, Callable[[dict[str, Any], random.Random], None]] = {
    "ring_radius": _ring_radius,
    "goal_length": _goal_length,
    "robot_count": _robot_count,
    "demo_robots": _demo_robots,
    "homography": _homography,
    "image_size": _image_size,
    "feature_nan": _feature_nan,
    "feature_robot": _feature_robot,
    "feature_far": _feature_far,
    "empty_segment": _empty_segment,
    "bool_for_number": _bool_for_number,
    "number_for_bool": _number_for_bool,
    "timeout": _timeout,
    "family": _family,
    "frame_past_video": _frame_past_video,
}


def _dump(task: dict[str, Any]) -> str:
    return yaml.safe_dump(task, sort_keys=False, width=4096)


def task_commands(
    kind: str, path: Path, folder: Path, expect: str, draw: bool = True
) -> list[Case]:
    """The reading commands on one task file: validate, inspect (drawing its graph when
    ``draw``: inspect reads the schema, not the semantic checks), run, eval."""
    graph, results = folder / "graph.png", folder / "results.json"
    inspect = ["inspect", str(path), *(["--graph", str(graph)] if draw else [])]
    return [
        Case(kind, ["validate", str(path)], expect, [path]),  # type: ignore[arg-type]
        Case(kind, inspect, "any", [path], [graph]),
        Case(kind, ["run", str(path), "--quiet"], expect, [path]),  # type: ignore[arg-type]
        Case(
            kind,
            ["eval", str(path), "--trials", "1", "--workers", "1", "--json", str(results)],
            expect,  # type: ignore[arg-type]
            [path],
            [results],
        ),
    ]


def sanity_case(rng: random.Random, folder: Path, name: str | None = None) -> list[Case]:
    """One targeted break of the base task (class ``name``, else drawn)."""
    name = name or rng.choice(sorted(SANITY_BREAKS))
    task = base_dict()
    SANITY_BREAKS[name](task, rng)
    path = folder / f"task_{name}.yaml"
    path.write_text(_dump(task))
    return task_commands(f"task:{name}", path, folder, "refused", draw=False)


# --- YAML that costs time or memory to read ------------------------------------------------


def _laughs(rng: random.Random) -> str:
    width, depth = rng.randint(6, 12), rng.randint(7, 12)
    lines = [f"a0: &a0 [{', '.join(['lol'] * width)}]"]
    for i in range(1, depth):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]")
    return "\n".join(lines) + f"\ntask: *a{depth - 1}\n"


def _deep(rng: random.Random) -> str:
    depth = rng.randint(33, 20_000)
    if rng.random() < 0.5:
        return "task: " + "[" * depth + "]" * depth + "\n"
    return "".join(f"{'  ' * i}k{i}:\n" for i in range(min(depth, 3000))) + "  " * 3000 + "x\n"


def _many_aliases(rng: random.Random) -> str:
    n = rng.randint(1_001, 5_000)
    return "a: &a 1\nb: [" + ", ".join(["*a"] * n) + "]\n" + BASE_TASK


def _recursive(rng: random.Random) -> str:
    return rng.choice(["a: &x [1, *x]\n", "a: &x {b: *x}\n", "a: &x [[[*x]]]\n"]) + BASE_TASK


def _scalar(rng: random.Random) -> str:
    bad = rng.choice(
        [
            "9" * rng.randint(4_400, 50_000),
            "!!python/object:os.system x",
            "!!binary '%%%'",
            "!!timestamp not-a-date",
            "!!int abc",
            "!!float x",
            "*undefined",
        ]
    )
    return BASE_TASK.replace("timeout_s: 30.0", f"timeout_s: {bad}")


def _bytes(rng: random.Random) -> bytes:
    choice = rng.randint(0, 3)
    if choice == 0:
        return BASE_TASK.encode()[: rng.randint(0, 200)] + b"\xff\xfe\x80" + b"\x00" * 10
    if choice == 1:
        return bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 4000)))
    if choice == 2:
        return BASE_TASK.encode().replace(b"task:", b"ta\x00sk:", 1)
    return b"\xef\xbb\xbf" + BASE_TASK.encode("utf-16")


YAML_BOMBS: dict[str, Callable[[random.Random], str | bytes]] = {
    "billion_laughs": _laughs,
    "deep_nesting": _deep,
    "many_aliases": _many_aliases,
    "recursive_alias": _recursive,
    "bad_scalar": _scalar,
    "bad_bytes": _bytes,
}


def bomb_case(rng: random.Random, folder: Path, name: str | None = None) -> list[Case]:
    name = name or rng.choice(sorted(YAML_BOMBS))
    body = YAML_BOMBS[name](rng)
    path = folder / f"bomb_{name}.yaml"
    path.write_bytes(body if isinstance(body, bytes) else body.encode())
    return task_commands(f"yaml:{name}", path, folder, "refused")


def special_input_cases(folder: Path) -> list[Case]:
    """Inputs that are no file: missing, a folder, a FIFO, a device, an oversized file."""
    missing, a_dir, fifo = folder / "missing.yaml", folder / "a_dir.yaml", folder / "fifo.yaml"
    a_dir.mkdir(exist_ok=True)
    if not fifo.exists():
        import os

        os.mkfifo(fifo)
    big = folder / "big.yaml"
    with big.open("w") as fh:  # just past the 16 MiB limit, as a valid-looking comment
        fh.write(BASE_TASK)
        fh.write(("#" + "x" * 1023 + "\n") * (16 * 1024 + 1))
    cases: list[Case] = []
    for kind, path in [
        ("missing", missing),
        ("folder", a_dir),
        ("fifo", fifo),
        ("device", Path("/dev/zero")),
        ("oversized", big),
    ]:
        cases += task_commands(f"input:{kind}", path, folder, "refused")
    return cases


# --- random mutations --------------------------------------------------------------------

TOKENS = [
    "", "null", "~", ".nan", ".inf", "-.inf", "1e400", "-1", "0", "true", "[]", "{}", "'x'",
    "&a", "*a", "!!binary x", "99999999999999999999999", "- x", ": :", "{", "]", "\t", "'",
    "k_start", "intruder", "encircler", "formation_line", "2.5e-300",
]  # fmt: skip


def mutate_text(text: str, rng: random.Random) -> str:
    """One to four random edits: lines deleted, doubled, swapped, re-indented, tokens
    replaced, a cut, or flipped bytes."""
    lines = text.splitlines()
    for _ in range(rng.randint(1, 4)):
        op = rng.randint(0, 6)
        i = rng.randrange(len(lines)) if lines else 0
        if not lines:
            lines = [rng.choice(TOKENS)]
        elif op == 0:
            del lines[i]
        elif op == 1:
            lines.insert(i, lines[i])
        elif op == 2:
            j = rng.randrange(len(lines))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == 3:
            lines[i] = " " * rng.randint(0, 7) + lines[i].lstrip()
        elif op == 4 and ":" in lines[i]:
            key = lines[i].split(":", 1)[0]
            lines[i] = f"{key}: {rng.choice(TOKENS)}"
        elif op == 5:
            cut = "\n".join(lines)[: rng.randint(0, len("\n".join(lines)))]
            lines = cut.splitlines()
        else:
            chars = list(lines[i]) or [" "]
            chars[rng.randrange(len(chars))] = chr(
                rng.choice([0x22, 0x27, 0x3A, 0x2D, 0x7B, 0x5B, 0x23])
            )
            lines[i] = "".join(chars)
    return "\n".join(lines) + "\n"


def mutant_cases(rng: random.Random, folder: Path, index: int = 0) -> tuple[Path, list[Case]]:
    """A random mutation of the base task, and validate and inspect on it (see
    :func:`follow_up`)."""
    path = folder / f"mutant_{index}.yaml"
    path.write_text(mutate_text(BASE_TASK, rng))
    graph = folder / "graph.png"
    return path, [
        Case("task:mutant", ["validate", str(path)], "any", [path]),
        Case("task:mutant", ["inspect", str(path), "--graph", str(graph)], "any", [path], [graph]),
    ]


def follow_up(path: Path, folder: Path) -> list[Case]:
    """A mutant that validate refused: run and eval must refuse it as well."""
    return [c for c in task_commands("task:mutant_refused", path, folder, "refused")[2:]]
