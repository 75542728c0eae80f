"""Damaged skill folders and hostile skill archives, through every command that reads a store.

The base is a real learned skill (``transport@1``: SAC's initial policy over the PD prior,
stored by :func:`lfdc.skills_lib.learned.skill_folder.store_skill`). A folder break copies
the base store and damages it (manifest cut, garbled, edited or absurd; a file changed,
missing, extra or replaced); every command that reads the store must refuse it with exit 1
and leave it byte for byte as it was. An archive break is a ``.tar.gz`` that
``lfdc skills import`` must refuse, leaving the store it would have gone into unchanged.
"""

from __future__ import annotations

import gzip
import io
import json
import math
import os
import random
import shutil
import tarfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tests.fuzz.judge import Case

EXAMPLE_TASK = Path(__file__).resolve().parents[2] / "examples" / "object_transport.yaml"
REF = "transport@1"
MANIFEST = "manifest.json"


def make_base_store(folder: Path) -> Path:
    """A store holding one real learned skill, trained for no gradient step (~10 s)."""
    from dataclasses import replace

    from lfdc.dsl.taskfile import load_task
    from lfdc.skills_lib.learned.config import LearnConfig
    from lfdc.skills_lib.learned.learn import train
    from lfdc.skills_lib.learned.skill_folder import store_skill
    from lfdc.skills_lib.learned.spec import contact_spec, learn_entries
    from lfdc.skills_lib.store import SkillStore

    untrained = LearnConfig(
        reward="ik", vec="dummy", n_envs=1, learning_starts=10_000, max_steps=50,
        eval_scenes=1, checkpoint_every_s=3600.0, select_scenes=0, budget_s=600.0,
    )  # fmt: skip
    task = load_task(EXAMPLE_TASK).task
    spec = contact_spec(task, learn_entries(task)[0])
    result = train(spec, replace(untrained), folder / "run")
    root = folder / "store"
    store_skill(result, SkillStore(root, shipped=False), "transport", 1)
    return root


# --- damaging a skill folder --------------------------------------------------------------


def _manifest(skill: Path) -> dict[str, Any]:
    return json.loads((skill / MANIFEST).read_text())


def _write_manifest(skill: Path, data: dict[str, Any]) -> None:
    (skill / MANIFEST).write_text(json.dumps(data, indent=2))  # NaN and Infinity as JS writes them


def _payload(skill: Path, rng: random.Random) -> Path:
    return skill / rng.choice(sorted(_manifest(skill)["files"]))


def _truncated(skill: Path, rng: random.Random) -> None:
    text = (skill / MANIFEST).read_bytes()
    (skill / MANIFEST).write_bytes(text[: rng.randrange(len(text))])


def _garbage(skill: Path, rng: random.Random) -> None:
    options: list[bytes] = [
        b"", b"null", b"[]", b"42", b'"transport"', b"{", b"\xff\xfe\x00{}",
        bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 4000))),
        b"[" * rng.randint(100, 5000),
    ]  # fmt: skip
    (skill / MANIFEST).write_bytes(rng.choice(options))


def _edit(data: dict[str, Any], rng: random.Random) -> None:
    files: dict[str, str] = data["files"]
    name = rng.choice(sorted(files))
    choice = rng.randrange(9)
    if choice == 0:
        files[name] = f"{rng.getrandbits(256):064x}"
    elif choice == 1:
        del files[name]
    elif choice == 2:
        files[f"weights_{rng.randint(0, 99)}.pth"] = "ab" * 32
    elif choice == 3:
        data["name"] = rng.choice(["rotate", "transprt", "Transport", "", "transport@1"])
    elif choice == 4:
        data["version"] = rng.choice([2, 7, None, "1", 1.5])
    elif choice == 5:
        data[rng.choice(["weights", "extra", "Files"])] = {}
    elif choice == 6:
        data["signature"]["robots_min"] = rng.choice([True, "two", 2.5, None, [2]])
    elif choice == 7:
        data["description"] = rng.choice([12, None, ["a"], {"a": 1}])
    else:
        files[name] = rng.choice(["", "xyz", "AB" * 32, "ab" * 31])


def _edited(skill: Path, rng: random.Random) -> None:
    data = _manifest(skill)
    _edit(data, rng)
    _write_manifest(skill, data)


def _absurd(data: dict[str, Any], rng: random.Random) -> None:
    choice = rng.randrange(11)
    if choice == 0:
        data["metrics"][rng.choice(["success_rate", "x"])] = rng.choice(
            [math.nan, math.inf, -math.inf]
        )
    elif choice == 1:
        data["details"]["learn_config"]["gamma"] = rng.choice([math.nan, math.inf])
    elif choice == 2:
        data["version"] = rng.choice([10**30, 2**63, 10**6 + 1, 10 ** rng.randint(7, 400)])
    elif choice == 3:
        data["version"] = rng.choice([0, -1, -(10**20)])
    elif choice == 4:
        data["kind"] = rng.choice(["magic", "PD", "", "learned ", "sac"])
    elif choice == 5:
        data["format"] = rng.choice([0, 2, 99, 10**12])
    elif choice == 6:
        sig = data["signature"]
        sig["robots_min"], sig["robots_max"] = rng.choice([(10**9, None), (5, 3), (0, 2), (2, 11)])
    elif choice == 7:
        data[rng.choice(["observation", "action"])]["shape"] = rng.choice(
            [[-1], [0], [10**12], [], [1] * 20]
        )
    elif choice == 8:
        data["action"][rng.choice(["low", "high"])] = rng.choice([math.nan, -math.inf])
    elif choice == 9:
        data["metrics"]["prior_alone_eval"] = {"success_rate": 10 ** rng.randint(19, 400)}
    else:
        data["metrics"]["nested"] = [[1.0, math.nan]]


def _absurd_values(skill: Path, rng: random.Random) -> None:
    data = _manifest(skill)
    _absurd(data, rng)
    _write_manifest(skill, data)


def _file_changed(skill: Path, rng: random.Random) -> None:
    path = _payload(skill, rng)
    data = bytearray(path.read_bytes())
    choice = rng.randrange(3)
    if choice == 0:
        for _ in range(rng.randint(1, 20)):
            data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        if bytes(data) == path.read_bytes():
            data.append(0)
    elif choice == 1:
        data = data[: rng.randrange(len(data))]
    else:
        data += bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 100)))
    path.write_bytes(bytes(data))


def _file_missing(skill: Path, rng: random.Random) -> None:
    _payload(skill, rng).unlink()


def _file_extra(skill: Path, rng: random.Random) -> None:
    choice = rng.randrange(4)
    if choice == 0:
        (skill / rng.choice(["notes.txt", ".hidden", "policy.pth.bak"])).write_text("extra\n")
    elif choice == 1:
        (skill / "sub" / "deeper").mkdir(parents=True)
        (skill / "sub" / "deeper" / "w.bin").write_bytes(b"\0" * rng.randint(0, 100))
    elif choice == 2:
        (skill / "link").symlink_to(rng.choice(["/etc/passwd", "/dev/zero", "policy.pth"]))
    else:
        os.mkfifo(skill / "pipe")


def _file_replaced(skill: Path, rng: random.Random) -> None:
    path = _payload(skill, rng)
    copy = skill.parent / f".{path.name}.copy"
    shutil.copyfile(path, copy)
    path.unlink()
    choice = rng.randrange(4)
    if choice == 0:
        path.mkdir()
    elif choice == 1:
        path.symlink_to(copy)  # same bytes, but a link: a skill holds plain files
    elif choice == 2:
        os.mkfifo(path)
    else:
        path.symlink_to("/dev/zero")


def _manifest_special(skill: Path, rng: random.Random) -> None:
    path = skill / MANIFEST
    text = path.read_text()
    path.unlink()
    choice = rng.randrange(5)
    if choice == 0:
        path.mkdir()
    elif choice == 1:
        copy = skill.parent / ".manifest.copy"
        copy.write_text(text)
        path.symlink_to(copy)
    elif choice == 2:
        path.symlink_to("/dev/zero")
    elif choice == 3:
        os.mkfifo(path)
    else:  # past the 16 MiB every reader stops at
        path.write_text(text[:-2] + ' , "details": "' + "x" * (17 * 2**20) + '"}')


def _folder_is_link(skill: Path, rng: random.Random) -> None:
    moved = skill.parent / ".transport-real"
    skill.rename(moved)
    skill.symlink_to(moved if rng.random() < 0.5 else "/tmp")


FOLDER_BREAKS: dict[str, Callable[[Path, random.Random], None]] = {
    "manifest_truncated": _truncated,
    "manifest_garbage": _garbage,
    "manifest_edited": _edited,
    "manifest_absurd": _absurd_values,
    "manifest_special": _manifest_special,
    "file_changed": _file_changed,
    "file_missing": _file_missing,
    "file_extra": _file_extra,
    "file_replaced": _file_replaced,
    "folder_is_link": _folder_is_link,
}


def _fresh_copy(base: Path, folder: Path, name: str) -> Path:
    store = folder / name
    shutil.rmtree(store, ignore_errors=True)
    shutil.copytree(base, store, symlinks=True)
    return store


def store_commands(kind: str, store: Path, folder: Path, video: Path) -> list[Case]:
    """Every command that reads ``store``; each must refuse it and leave it unchanged."""
    s = str(store)
    tar, compiled = folder / "exported.tar.gz", folder / "compiled.yaml"
    task = str(EXAMPLE_TASK)
    table: list[tuple[list[str], list[Path]]] = [
        (["skills", "list", "--skills", s], []),
        (["skills", "list", "--json", "--skills", s], []),
        (["skills", "show", REF, "--skills", s], []),
        (["skills", "show", "transport", "--json", "--skills", s], []),
        (["skills", "export", "transport", "-o", str(tar), "--skills", s], [tar]),
        (["run", task, "--skills", s, "--quiet"], []),
        (["eval", task, "--skills", s, "--trials", "1", "--workers", "1"], []),
        (["compile", str(video), "-o", str(compiled), "--skills", s], [compiled]),
    ]  # fmt: skip
    return [Case(kind, argv, "refused", [store, EXAMPLE_TASK, video], outs) for argv, outs in table]


def folder_case(rng: random.Random, folder: Path, base: Path, video: Path, name: str) -> list[Case]:
    """The base store with ``transport@1`` damaged by ``name``, through every reading command."""
    store = _fresh_copy(base, folder, f"store_{name}")
    FOLDER_BREAKS[name](store / REF, rng)
    return store_commands(f"skill:{name}", store, folder, video)


# --- hostile archives ---------------------------------------------------------------------


def _member(name: str, data: bytes = b"", kind: bytes = tarfile.REGTYPE) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type, info.size, info.mode = kind, len(data) if kind == tarfile.REGTYPE else 0, 0o644
    return info


def _pack(path: Path, members: list[tuple[tarfile.TarInfo, bytes]], gz: bool = True) -> None:
    buffer = io.BytesIO()
    with tarfile.open(fileobj=buffer, mode="w", format=tarfile.PAX_FORMAT) as tar:
        for info, data in members:
            tar.addfile(info, io.BytesIO(data) if info.isfile() else None)
    raw = buffer.getvalue()
    path.write_bytes(gzip.compress(raw, mtime=0) if gz else raw)


def _skill_members(skill: Path, top: str = REF) -> list[tuple[tarfile.TarInfo, bytes]]:
    members = []
    for p in sorted(skill.rglob("*")):
        if p.is_file() and not p.is_symlink():
            data = p.read_bytes()
            members.append((_member(f"{top}/{p.relative_to(skill).as_posix()}", data), data))
    return members


def _huge_header(path: Path, rng: random.Random) -> None:
    """A header declaring gigabytes, with no data behind it: refused at the header."""
    info = _member(f"{REF}/policy.pth")
    info.size = rng.choice([2**31, 2**33, 10**11])
    header = info.tobuf(format=tarfile.GNU_FORMAT)
    path.write_bytes(gzip.compress(header + b"\0" * rng.randint(0, 4096), mtime=0))


def archive_bytes(path: Path, base_skill: Path, name: str, rng: random.Random) -> None:
    """Write the hostile archive ``name`` to ``path``."""
    good = _skill_members(base_skill)
    evil = b"evil\n"
    if name == "dotdot":
        target = rng.choice([f"{REF}/../../escaped", "../escaped", f"{REF}/a/../../../x"])
        _pack(path, [*good, (_member(target, evil), evil)])
    elif name == "absolute":
        target = rng.choice(["/tmp/lfdc_fuzz_escaped", f"/{REF}/policy.pth", "//etc/x"])
        _pack(path, [*good, (_member(target, evil), evil)])
    elif name == "link":
        kind = rng.choice([tarfile.SYMTYPE, tarfile.LNKTYPE])
        info = _member(f"{REF}/{rng.choice(['link', 'policy.pth'])}", kind=kind)
        info.linkname = rng.choice(["/etc/passwd", "../../x", "manifest.json", "/dev/zero"])
        _pack(path, [*good, (info, b"")])
    elif name == "special":
        kind = rng.choice([tarfile.FIFOTYPE, tarfile.CHRTYPE, tarfile.BLKTYPE])
        _pack(path, [*good, (_member(f"{REF}/dev", kind=kind), b"")])
    elif name == "huge":
        _huge_header(path, rng)
    elif name == "many":
        many = [(_member(f"{REF}/m/{i}"), b"") for i in range(10_001 + rng.randint(0, 50))]
        _pack(path, [*good, *many])
    elif name == "not_tar":
        choice = rng.randrange(6)
        if choice == 0:
            path.write_bytes(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 20_000))))
        elif choice == 1:
            path.write_text("not an archive\n" * rng.randint(1, 50))
        elif choice == 2:
            path.write_bytes(b"")
        elif choice == 3:
            path.write_bytes(gzip.compress(bytes(rng.getrandbits(8) for _ in range(5000))))
        elif choice == 4:
            path.write_bytes(b"PK\x03\x04" + bytes(rng.getrandbits(8) for _ in range(300)))
        else:
            path.mkdir()
    elif name == "truncated":
        _pack(path, good)
        data = path.read_bytes()
        path.write_bytes(data[: rng.randrange(len(data) - 8)])  # the gzip trailer goes first
    elif name == "layout":
        choice = rng.randrange(4)
        if choice == 0:  # two skills in one archive
            _pack(path, [*good, *_skill_members(base_skill, "rotate@1")])
        elif choice == 1:  # no manifest
            _pack(path, [m for m in good if not m[0].name.endswith(MANIFEST)])
        elif choice == 2:  # files loose at the top
            _pack(path, [(_member(m[0].name.split("/", 1)[1], m[1]), m[1]) for m in good])
        else:  # a folder whose name is not the manifest's skill
            _pack(path, _skill_members(base_skill, rng.choice(["rotate@1", "evil", "transport@2"])))
    else:  # "damaged": a well-formed archive of a damaged skill folder
        _damaged_archive(path, base_skill, rng)


def _damaged_archive(path: Path, base_skill: Path, rng: random.Random) -> None:
    """A well-formed archive of a damaged copy of the skill (links and FIFOs are not packed,
    so a break that adds only those is drawn again)."""
    good = _skill_members(base_skill)
    breaks = ["manifest_truncated", "manifest_garbage", "manifest_edited", "manifest_absurd",
              "file_changed", "file_missing", "file_extra"]  # fmt: skip
    work = path.parent / f".damaged_{rng.getrandbits(32):08x}"
    try:
        for _ in range(20):
            shutil.rmtree(work, ignore_errors=True)
            skill = work / REF
            shutil.copytree(base_skill, skill)
            FOLDER_BREAKS[rng.choice(breaks)](skill, rng)
            members = _skill_members(skill)
            if [(m.name, d) for m, d in members] != [(m.name, d) for m, d in good]:
                _pack(path, members)
                return
        raise AssertionError("no damage drawn in 20 tries")
    finally:
        shutil.rmtree(work, ignore_errors=True)


ARCHIVE_BREAKS = (
    "dotdot", "absolute", "link", "special", "huge", "many", "not_tar", "truncated",
    "layout", "damaged",
)  # fmt: skip


def archive_case(rng: random.Random, folder: Path, base: Path, name: str) -> list[Case]:
    """A hostile archive imported into a copy of the base store and into an empty store."""
    path = folder / f"archive_{name}.tar.gz"
    if path.is_dir():  # the last case of this name may have made a folder or a file here
        shutil.rmtree(path)
    path.unlink(missing_ok=True)
    archive_bytes(path, base / REF, name, rng)
    store = _fresh_copy(base, folder, "store_import")
    empty = folder / "store_empty"
    shutil.rmtree(empty, ignore_errors=True)
    empty.mkdir()
    return [
        Case(f"archive:{name}", ["skills", "import", str(path), *flags, "--skills", str(s)],
             "refused", [path, s])
        for s in (store, empty)
        for flags in ([], ["--new-version"])
    ]  # fmt: skip
