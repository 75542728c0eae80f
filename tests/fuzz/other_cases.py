"""Bad scene files, broken videos, bad command-line numbers and outputs that must be refused.

Makers take a ``random.Random`` and a folder, as in :mod:`tests.fuzz.task_cases`.
"""

from __future__ import annotations

import math
import os
import random
from pathlib import Path
from typing import Any

import yaml

from tests.fuzz.judge import Case
from tests.fuzz.task_cases import mutate_text

EXAMPLE_TASK = Path(__file__).resolve().parents[2] / "examples" / "intruder_attack.yaml"


def base_scene_text() -> str:
    from lfdc.sim.generate import generate_scene
    from lfdc.sim.scene import scene_to_yaml

    return scene_to_yaml(generate_scene("intruder_attack", 3))


def scene_commands(kind: str, path: Path, folder: Path, expect: str) -> list[Case]:
    video = folder / "view.mp4"
    return [
        Case(
            kind,
            ["sim", "view", str(path), "-o", str(video), "--seconds", "0.1"],
            expect,  # type: ignore[arg-type]
            [path],
            [video],
        ),
        Case(
            kind,
            ["run", str(EXAMPLE_TASK), "--scene", str(path), "--quiet"],
            expect,  # type: ignore[arg-type]
            [path, EXAMPLE_TASK],
        ),
    ]


def _bad_number(rng: random.Random) -> Any:
    return rng.choice([math.nan, math.inf, -math.inf, 1e308, True, False])


def _break_scene(scene: dict[str, Any], name: str, rng: random.Random) -> None:
    robots = scene["robots"]
    if name == "pose":
        robots[rng.randrange(len(robots))][rng.choice(["x", "y", "theta"])] = _bad_number(rng)
    elif name == "fps":
        scene.setdefault("camera", {})["fps"] = rng.choice([0, -1, 1e9, math.nan, 0.5, 241])
    elif name == "too_many_robots":
        n = rng.randint(11, 40)
        scene["robots"] = [
            {"id": i, "x": 0.05 + 0.07 * (i % 10), "y": 0.05 + 0.1 * (i // 10)} for i in range(n)
        ]
    elif name == "seed":
        target = (
            scene
            if rng.random() < 0.5
            else scene.setdefault("camera", {}).setdefault("effects", {})
        )
        target["seed"] = -rng.randint(1, 10**20)
    elif name == "table":
        scene["table"] = {
            rng.choice(["width_m", "height_m"]): rng.choice([1e300, 0, -1, math.nan, 6.0, math.inf])
        }
    elif name == "mass":
        scene["objects"][0]["mass_kg"] = rng.choice([1e12, 0, -1, math.inf, 51.0])
    elif name == "overlap":
        robots[1]["x"], robots[1]["y"] = robots[0]["x"], robots[0]["y"]
    elif name == "off_table":
        robots[0]["x"] = rng.choice([5.0, -0.5, 0.81, 100.0])
    elif name == "colour":
        scene["objects"][0]["colour"] = rng.choice(["mauve", "rd", "RED", ""])
    elif name == "size":
        scene["objects"][0]["size_m"] = rng.choice([0, -0.04, math.nan, 10.0])
    elif name == "appear":
        scene["objects"][0]["appear_s"] = rng.choice([1e9, -1, math.inf, 3601.0])


SCENE_BREAKS = (
    "pose", "fps", "too_many_robots", "seed", "table", "mass", "overlap", "off_table",
    "colour", "size", "appear",
)  # fmt: skip


def scene_case(rng: random.Random, folder: Path, base: str, name: str | None = None) -> list[Case]:
    name = name or rng.choice(SCENE_BREAKS)
    scene = yaml.safe_load(base)
    _break_scene(scene, name, rng)
    path = folder / f"scene_{name}.yaml"
    path.write_text(yaml.safe_dump(scene, sort_keys=False))
    return scene_commands(f"scene:{name}", path, folder, "refused")


def scene_mutant(rng: random.Random, folder: Path, base: str, index: int = 0) -> list[Case]:
    """A random mutation of a scene: sim view must never break on it."""
    path = folder / f"scene_mutant_{index}.yaml"
    path.write_text(mutate_text(base, rng))
    return scene_commands("scene:mutant", path, folder, "any")[:1]


# --- videos --------------------------------------------------------------------------------


def make_base_video(folder: Path) -> Path:
    """A real 15-frame overhead video of a generated scene, made with the simulator's camera."""
    from typer.testing import CliRunner

    from lfdc.cli import app

    scene, video = folder / "video_scene.yaml", folder / "base.mp4"
    scene.write_text(base_scene_text())
    result = CliRunner().invoke(
        app, ["sim", "view", str(scene), "-o", str(video), "--seconds", "0.5"]
    )
    assert result.exit_code == 0, result.output
    return video


VIDEO_BREAKS = ("truncated", "flipped", "empty", "random", "text", "png", "folder", "missing")


def video_case(rng: random.Random, folder: Path, base: Path, name: str | None = None) -> list[Case]:
    name = name or rng.choice(VIDEO_BREAKS)
    data = base.read_bytes()
    path = folder / f"video_{name}.mp4"
    expect = "refused"
    if name == "truncated":
        path.write_bytes(data[: rng.randint(0, len(data) - 1)])
        expect = "any"
    elif name == "flipped":
        buf = bytearray(data)
        for _ in range(rng.randint(1, 50)):
            buf[rng.randrange(len(buf))] = rng.getrandbits(8)
        path.write_bytes(bytes(buf))
        expect = "any"
    elif name == "empty":
        path.write_bytes(b"")
    elif name == "random":
        path.write_bytes(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 20_000))))
    elif name == "text":
        path.write_text("not a video\n" * rng.randint(1, 100))
    elif name == "png":
        path.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(rng.getrandbits(8) for _ in range(500)))
    elif name == "folder":
        path.mkdir(exist_ok=True)
    else:
        path = folder / "no_such_video.mp4"
    out = folder / "compiled.yaml"
    argv = ["compile", str(path), "-o", str(out)]
    return [Case(f"video:{name}", argv, expect, [path], [out])]  # type: ignore[arg-type]


PROFILE = (
    Path(__file__).resolve().parents[2] / "lfdc" / "compiler" / "profiles" / "sim_overhead.yaml"
)
PROFILE_BREAKS = ("laughs", "deep", "nan", "bool", "garbage", "folder")


def profile_case(rng: random.Random, folder: Path, video: Path, name: str) -> list[Case]:
    """A camera profile no compile may read (``compile --profile``)."""
    text = PROFILE.read_text()
    path = folder / f"profile_{name}.yaml"
    if name == "laughs":
        path.write_text("a0: &a0 [" + ", ".join(["x"] * 10) + "]\n" + "".join(
            f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]\n" for i in range(1, 8)
        ))  # fmt: skip
    elif name == "deep":
        path.write_text("name: " + "[" * rng.randint(40, 900) + "\n")
    elif name == "nan":
        path.write_text(text.replace("width_m: 0.80", f"width_m: {rng.choice(['.nan', '.inf'])}"))
    elif name == "bool":
        path.write_text(text.replace("fps_hint: 30", "fps_hint: true"))
    elif name == "garbage":
        path.write_bytes(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 3000))))
    else:
        path.mkdir(exist_ok=True)
    out = folder / "compiled.yaml"
    argv = ["compile", str(video), "-o", str(out), "--profile", str(path)]
    return [Case(f"profile:{name}", argv, "refused", [path, video], [out])]


# --- command-line numbers ------------------------------------------------------------------


def usage_cases(folder: Path, task: Path, scene: Path) -> list[Case]:
    """Every bounded option with values it must refuse as a usage error naming it."""
    out = str(folder / "o.mp4")
    table: list[tuple[list[str], str, list[str]]] = [
        (["sim", "view", str(scene), "-o", out], "--seconds",
         ["inf", "-inf", "nan", "1e308", "-1", "3601", "abc", ""]),
        (["eval", str(task), "--workers", "1"], "--trials", ["0", "-1", "1000000000", "abc", "1.5"]),
        (["eval", str(task), "--trials", "1"], "--workers", ["0", "-3", "1000000"]),
        (["eval", str(task), "--trials", "1"], "--robots", ["0", "11", "-5"]),
        (["run", str(task), "--quiet"], "--robots", ["0", "11", "-5", "abc"]),
        (["run", str(task), "--quiet"], "--seed", ["abc", "1.5", "", "1e3"]),
        (["eval", str(task), "--trials", "1"], "--seed", ["abc", "0x10", "-"]),
        (["sim", "generate", "intruder_attack", "-o", str(folder / "g.yaml")], "--robots",
         ["0", "11"]),
        (["sim", "generate", "intruder_attack", "-o", str(folder / "g.yaml")], "--seed",
         ["abc", "2.5"]),
        (["demo", "record", "intruder_attack", "-o", out], "--robots", ["0", "11", "-1"]),
        (["demo", "record", "intruder_attack", "-o", str(folder / "d")], "--count",
         ["0", "-1", "1000000000"]),
        (["demo", "record", "intruder_attack", "-o", out], "--seed", ["x", "0.5"]),
    ]  # fmt: skip
    cases = []
    for argv, option, values in table:
        for value in values:
            path_out = [Path(out), folder / "g.yaml", folder / "d"]
            cases.append(
                Case(f"option:{option}", [*argv, option, value], "usage", [task, scene],
                     path_out, option)
            )  # fmt: skip
    return cases


def seed_cases(rng: random.Random, folder: Path, task: Path, n: int) -> list[Case]:
    """Any integer is a seed: ``sim generate`` takes each, ``run`` runs on each."""
    cases = []
    for i in range(n):
        seed = rng.choice([-1, -(2**70), 2**64 + rng.randint(0, 9), rng.randint(-(10**30), 10**30)])
        out = folder / f"seed_{i}.yaml"
        argv = ["sim", "generate", "intruder_attack", "-o", str(out), f"--seed={seed}"]
        cases.append(Case("option:seed", argv, "ok"))
        if i % 4 == 0:
            run = ["run", str(task), f"--seed={seed}", "--quiet"]
            cases.append(Case("option:seed_run", run, "any", [task]))
    return cases


# --- outputs -----------------------------------------------------------------------------


def output_cases(folder: Path, task: Path, scene: Path, video: Path) -> list[Case]:
    """Outputs that are inputs, folders, or below a file: each refused before any work."""
    links = folder / "links"
    links.mkdir(exist_ok=True)
    soft_task, hard_task = links / "soft.mp4", links / "hard.json"
    soft_scene, soft_video = links / "scene.mp4", links / "video.yaml"
    for link, target in [(soft_task, task), (soft_scene, scene), (soft_video, video)]:
        if not link.is_symlink():
            link.symlink_to(target)
    if not hard_task.exists():
        os.link(task, hard_task)
    dot_task = Path(str(task.parent) + "/./" + task.name)
    a_dir, a_file = folder / "out_dir.mp4", folder / "a_file"
    a_dir.mkdir(exist_ok=True)
    a_file.write_text("x")
    under = a_file / "sub"
    t, s, v = str(task), str(scene), str(video)
    table: list[tuple[str, list[str], list[Path]]] = [
        ("same", ["eval", t, "--trials", "1", "--json", t], [task]),
        ("dot", ["eval", t, "--trials", "1", "--json", str(dot_task)], [task]),
        ("hardlink", ["eval", t, "--trials", "1", "--json", str(hard_task)], [task]),
        ("same", ["inspect", t, "--graph", t], [task]),
        ("symlink", ["run", t, "--quiet", "--record", str(soft_task)], [task]),
        ("symlink", ["run", t, "--quiet", "--scene", s, "--record", str(soft_scene)], [scene]),
        ("same", ["compile", v, "-o", v], [video]),
        ("symlink", ["compile", v, "-o", str(soft_video)], [video]),
        ("twice", ["compile", v, "-o", str(folder / "c.yaml"), "--timeline",
                   str(folder / "c.yaml")], [folder / "c.yaml"]),
        ("symlink", ["sim", "view", s, "-o", str(soft_scene)], [scene]),
        ("folder", ["eval", t, "--trials", "1", "--json", str(a_dir)], [a_dir]),
        ("folder", ["inspect", t, "--graph", str(a_dir)], [a_dir]),
        ("folder", ["schema", "-o", str(a_dir)], [a_dir]),
        ("folder", ["sim", "generate", "intruder_attack", "-o", str(a_dir)], [a_dir]),
        ("folder", ["demo", "record", "intruder_attack", "-o", str(a_dir)], [a_dir]),
        ("folder", ["run", t, "--quiet", "--record", str(a_dir)], [a_dir]),
        ("folder", ["sim", "view", s, "-o", str(a_dir)], [a_dir]),
        ("folder", ["compile", v, "-o", str(a_dir)], [a_dir]),
        ("under_file", ["schema", "-o", str(under / "s.json")], [under / "s.json"]),
        ("under_file", ["eval", t, "--trials", "1", "--json", str(under / "e.json")],
         [under / "e.json"]),
        ("under_file", ["inspect", t, "--graph", str(under / "g.png")], [under / "g.png"]),
        ("under_file", ["sim", "generate", "intruder_attack", "-o", str(under / "g.yaml")],
         [under / "g.yaml"]),
        ("under_file", ["demo", "record", "intruder_attack", "-o", str(under / "d.mp4")],
         [under / "d.mp4"]),
        ("under_file", ["demo", "record", "intruder_attack", "--count", "2", "-o",
                        str(under / "d")], [under / "d"]),
        ("under_file", ["run", t, "--quiet", "--record", str(under / "r.mp4")],
         [under / "r.mp4"]),
        ("under_file", ["sim", "view", s, "-o", str(under / "v.mp4")], [under / "v.mp4"]),
        ("under_file", ["compile", v, "-o", str(under / "t.yaml")], [under / "t.yaml"]),
    ]  # fmt: skip
    inputs = [task, scene, video, a_file]
    return [Case(f"output:{kind}", argv, "refused", inputs, outs) for kind, argv, outs in table]
