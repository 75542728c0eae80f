"""The skill store: versions, integrity on load, atomic and concurrent writes, safe archives."""

from __future__ import annotations

import contextlib
import io
import multiprocessing
import os
import tarfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfdc.errors import LfdcError, UnknownSkillError
from lfdc.skills_lib.archive import UnsafeArchiveError
from lfdc.skills_lib.manifest import (
    MANIFEST_FILE,
    DemoRecord,
    SkillManifest,
    SkillSignature,
    SpaceSpec,
    sha256_file,
)
from lfdc.skills_lib.registry import APRIORI_SKILLS, LEARNED_ENTRY_POINT
from lfdc.skills_lib.store import (
    STALE_WORK_FOLDER_S,
    ReadOnlySkillError,
    SkillExistsError,
    SkillIntegrityError,
    SkillStore,
    SkillStoreError,
    default_root,
    registry_with_store,
)

SHIPPED = [*(spec.id for spec in APRIORI_SKILLS), "segment_skills@7"]


def transport_manifest(version: int | None = None) -> SkillManifest:
    return SkillManifest(
        name="transport",
        version=version,
        kind="learned",
        description="push an object to a goal pose",
        signature=SkillSignature(
            goal_types=["object_pose"], robots_min=2, robots_max=2, entity_kinds=["object"]
        ),
        observation=SpaceSpec(shape=[12]),
        action=SpaceSpec(shape=[4], low=-1.0, high=1.0),
        demos=[DemoRecord(path="demos/object_transport_0.mp4", sha256="ab" * 32)],
        metrics={"success_rate": 0.93},
    )


def assemble(folder: Path, seed: int = 0) -> Path:
    """A skill folder as `lfdc learn` leaves it: weights and a nested classifier file."""
    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True)
    np.save(folder / "policy.npy", rng.normal(size=(64, 64)).astype(np.float32))
    (folder / "classifier").mkdir()
    (folder / "classifier" / "classifier.json").write_text('{"threshold": 0.5}\n')
    return folder


@pytest.fixture
def store(tmp_path: Path) -> SkillStore:
    return SkillStore(tmp_path / "skills")


def test_add_get_and_list_a_skill(store: SkillStore, tmp_path: Path) -> None:
    source = assemble(tmp_path / "built")
    stored = store.add(source, transport_manifest())
    assert stored.ref == "transport@1"
    assert stored.path == store.root / "transport@1"
    assert (source / "policy.npy").is_file()  # the source is left as it was
    got = store.get("transport@1")
    assert got.manifest.files == {
        "classifier/classifier.json": sha256_file(source / "classifier" / "classifier.json"),
        "policy.npy": sha256_file(source / "policy.npy"),
    }
    assert got.manifest.version == 1 and got.manifest.library_versions["lfdc"]
    assert got.manifest.created_utc is not None
    assert [s.ref for s in store.list()] == sorted([*SHIPPED, "transport@1"])
    assert not any(p.name.startswith(".") for p in store.root.iterdir())  # staging is gone


def test_versions_count_up_and_a_bare_name_is_the_newest(store: SkillStore, tmp_path: Path) -> None:
    refs = [store.add(assemble(tmp_path / f"b{i}", i), transport_manifest()).ref for i in range(3)]
    assert refs == ["transport@1", "transport@2", "transport@3"]
    assert store.resolve("transport") == "transport@3"
    assert store.get("transport").version == 3
    assert store.add(assemble(tmp_path / "b9", 9), transport_manifest(version=7)).ref == (
        "transport@7"
    )
    # A taken version is never overwritten: the next free one is used.
    assert store.add(assemble(tmp_path / "b10", 10), transport_manifest(version=2)).ref == (
        "transport@8"
    )
    assert store.get("transport@2").manifest.files["policy.npy"] == sha256_file(
        tmp_path / "b1" / "policy.npy"
    )


def test_unknown_and_malformed_refs_say_what_exists(store: SkillStore, tmp_path: Path) -> None:
    store.add(assemble(tmp_path / "b"), transport_manifest())
    with pytest.raises(UnknownSkillError, match=r"unknown skill 'transport@4'.*'transport@1'"):
        store.get("transport@4")
    with pytest.raises(UnknownSkillError, match=r"no skill named 'transprt'.*'transport'"):
        store.get("transprt")
    with pytest.raises(UnknownSkillError, match="malformed skill reference 'Transport@x'"):
        store.resolve("Transport@x")
    assert store.resolve("approach") == "approach@1"


def test_a_tampered_file_is_refused_naming_both_hashes(store: SkillStore, tmp_path: Path) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    expected = stored.manifest.files["policy.npy"]
    policy = stored.path / "policy.npy"
    data = bytearray(policy.read_bytes())
    data[-1] ^= 0xFF
    policy.write_bytes(bytes(data))
    with pytest.raises(SkillIntegrityError) as err:
        store.get("transport")
    message = str(err.value)
    assert f"{policy}: sha256 differs (expected {expected}, actual {sha256_file(policy)}" in message
    assert "\n" not in message


def test_a_truncated_file_is_refused(store: SkillStore, tmp_path: Path) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    policy = stored.path / "policy.npy"
    policy.write_bytes(policy.read_bytes()[:100])
    with pytest.raises(SkillIntegrityError, match=r"policy.npy: sha256 differs .*; 100 bytes\)"):
        store.get("transport@1")


def test_missing_and_extra_files_are_named(store: SkillStore, tmp_path: Path) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    (stored.path / "classifier" / "classifier.json").unlink()
    with pytest.raises(SkillIntegrityError, match=r"classifier/classifier.json: missing file"):
        store.get("transport@1")
    (stored.path / "classifier" / "classifier.json").write_text('{"threshold": 0.5}\n')
    store.get("transport@1")
    (stored.path / "notes.txt").write_text("hello")
    with pytest.raises(SkillIntegrityError, match=r"notes.txt: extra file \(not in the manifest\)"):
        store.get("transport@1")


def test_a_half_copied_skill_without_manifest_is_refused_and_reported(
    store: SkillStore, tmp_path: Path
) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    (stored.path / MANIFEST_FILE).unlink()
    with pytest.raises(SkillIntegrityError, match=r"transport@1/manifest.json: missing"):
        store.get("transport")
    assert "transport@1" not in [s.ref for s in store.list()]
    assert "missing" in store.damaged()["transport@1"]
    # The newest is damaged: a bare name does not fall back to an older version silently.
    assert store.resolve("transport") == "transport@1"


def test_an_edited_manifest_is_refused(store: SkillStore, tmp_path: Path) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    manifest = stored.path / MANIFEST_FILE
    manifest.write_text(manifest.read_text().replace('"kind": "learned"', '"kind": "magic"'))
    with pytest.raises(SkillIntegrityError, match=r"manifest.json: kind: Input should be"):
        store.get("transport@1")
    manifest.write_text(stored.manifest.model_copy(update={"version": 5}).to_json())
    with pytest.raises(SkillIntegrityError, match=r"names skill 'transport@5' but its folder"):
        store.get("transport@1")


def test_add_refuses_a_folder_that_is_not_what_its_manifest_says(
    store: SkillStore, tmp_path: Path
) -> None:
    source = assemble(tmp_path / "b")
    claimed = transport_manifest().model_copy(update={"files": {"policy.npy": "0" * 64}})
    with pytest.raises(SkillIntegrityError, match=r"cannot add skill 'transport'.*policy.npy"):
        store.add(source, claimed)
    (source / "link").symlink_to(source / "policy.npy")
    with pytest.raises(SkillStoreError, match=r"link: not a plain file"):
        store.add(source, transport_manifest())
    assert store.folders() == {}


def _add_many(root: str, worker: int, count: int, barrier: object) -> None:
    store = SkillStore(root)
    barrier.wait()  # type: ignore[attr-defined]
    for i in range(count):
        folder = Path(root).parent / f"w{worker}_{i}"
        assemble(folder, seed=1000 * worker + i)
        store.add(folder, transport_manifest())


def test_two_processes_adding_at_once_lose_nothing(tmp_path: Path) -> None:
    root = tmp_path / "skills"
    count = 12
    ctx = multiprocessing.get_context("spawn")
    barrier = ctx.Barrier(2)
    workers = [ctx.Process(target=_add_many, args=(str(root), w, count, barrier)) for w in (1, 2)]
    for proc in workers:
        proc.start()
    for proc in workers:
        proc.join(timeout=120)
        assert proc.exitcode == 0
    store = SkillStore(root)
    assert store.versions("transport") == list(range(1, 2 * count + 1))
    stored_policies = {
        store.get(f"transport@{v}").manifest.files["policy.npy"] for v in range(1, 25)
    }
    sources = {
        sha256_file(tmp_path / f"w{w}_{i}" / "policy.npy") for w in (1, 2) for i in range(count)
    }
    assert stored_policies == sources  # each worker's every skill is there, once
    assert not any(p.name.startswith(".") for p in root.iterdir())


def test_remove_needs_a_version_and_spares_shipped_skills(
    store: SkillStore, tmp_path: Path
) -> None:
    store.add(assemble(tmp_path / "b1", 1), transport_manifest())
    store.add(assemble(tmp_path / "b2", 2), transport_manifest())
    with pytest.raises(SkillStoreError, match="'transport' alone means the newest, 'transport@2'"):
        store.remove("transport")
    store.remove("transport@2")
    assert store.resolve("transport") == "transport@1"
    with pytest.raises(ReadOnlySkillError, match="'approach@1' ships with lfdc"):
        store.remove("approach@1")
    with pytest.raises(ReadOnlySkillError, match="'segment_skills@7' ships with lfdc"):
        store.remove("segment_skills@7")


def test_export_then_import_into_another_store(store: SkillStore, tmp_path: Path) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    tar = store.export("transport", tmp_path / "t.tar.gz")
    again = store.export("transport@1", tmp_path / "t2.tar.gz")
    assert tar.read_bytes() == again.read_bytes()  # reproducible
    other = SkillStore(tmp_path / "other")
    imported = other.import_(tar)
    assert imported.ref == "transport@1"
    assert imported.manifest == stored.manifest
    assert other.get("transport@1").manifest.files == stored.manifest.files
    assert other.import_(tar).ref == "transport@1"  # identical: nothing written, no error


def test_import_never_overwrites_a_different_version(store: SkillStore, tmp_path: Path) -> None:
    store.add(assemble(tmp_path / "b"), transport_manifest())
    tar = store.export("transport@1", tmp_path / "t.tar.gz")
    other = SkillStore(tmp_path / "other")
    mine = other.add(assemble(tmp_path / "mine", seed=5), transport_manifest())
    with pytest.raises(SkillExistsError, match=r"'transport@1' is already in .* --new-version"):
        other.import_(tar)
    assert other.get("transport@1").manifest.files == mine.manifest.files
    assert other.import_(tar, new_version=True).ref == "transport@2"
    with pytest.raises(ReadOnlySkillError, match="ships with lfdc"):
        store.export("approach", tmp_path / "a.tar.gz")


def _tar_with(tmp_path: Path, name: str, *members: tarfile.TarInfo) -> Path:
    path = tmp_path / name
    with tarfile.open(path, "w:gz") as tar:
        for member in members:
            data = b"x" * member.size if member.isfile() else None
            tar.addfile(member, io.BytesIO(data) if data is not None else None)
    return path


def _file(name: str) -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.size = 3
    return info


def _special(name: str, kind: bytes, link: str = "") -> tarfile.TarInfo:
    info = tarfile.TarInfo(name)
    info.type, info.linkname = kind, link
    return info


@pytest.mark.parametrize(
    ("member", "why"),
    [
        (_file("/etc/evil"), "absolute path"),
        (_file("transport@1/../../evil"), "path with '..'"),
        (_special("transport@1/policy.npy", tarfile.SYMTYPE, "/etc/passwd"), "link"),
        (_special("transport@1/hard", tarfile.LNKTYPE, "transport@1/manifest.json"), "link"),
        (_special("transport@1/dev", tarfile.CHRTYPE), "device"),
        (_special("transport@1/fifo", tarfile.FIFOTYPE), "device, fifo"),
    ],
    ids=["absolute", "dotdot", "symlink", "hardlink", "device", "fifo"],
)
def test_an_unsafe_archive_is_refused(
    store: SkillStore, tmp_path: Path, member: tarfile.TarInfo, why: str
) -> None:
    tar = _tar_with(tmp_path, "bad.tar.gz", _file("transport@1/manifest.json"), member)
    with pytest.raises(UnsafeArchiveError, match=rf"member '{member.name}': {why}"):
        store.import_(tar)
    assert store.folders() == {}
    assert not (tmp_path / "evil").exists() and not Path("/etc/evil").exists()


def test_a_broken_or_tampered_archive_is_refused(store: SkillStore, tmp_path: Path) -> None:
    store.add(assemble(tmp_path / "b"), transport_manifest())
    tar = store.export("transport@1", tmp_path / "t.tar.gz")
    truncated = tmp_path / "cut.tar.gz"
    truncated.write_bytes(tar.read_bytes()[: len(tar.read_bytes()) // 2])
    other = SkillStore(tmp_path / "other")
    with pytest.raises(SkillStoreError, match=r"cut.tar.gz: not a readable skill archive"):
        other.import_(truncated)
    with pytest.raises(SkillStoreError, match=r"nope.tar.gz: no such file"):
        other.import_(tmp_path / "nope.tar.gz")
    # A policy swapped inside the archive, manifest unchanged.
    with tarfile.open(tar) as src:
        members = [(m, src.extractfile(m).read()) for m in src.getmembers()]  # type: ignore[union-attr]
    forged = tmp_path / "forged.tar.gz"
    with tarfile.open(forged, "w:gz") as out:
        for member, data in members:
            if member.name.endswith("policy.npy"):
                data = data[:-1] + b"\0"
            out.addfile(member, io.BytesIO(data))
    with pytest.raises(
        SkillIntegrityError, match=r"forged.tar.gz:transport@1/policy.npy: sha256 differs"
    ):
        other.import_(forged)
    assert other.folders() == {}


def test_shipped_skills_are_listed_read_only_and_checked(store: SkillStore) -> None:
    shipped = {s.ref: s for s in store.list() if s.read_only}
    assert sorted(shipped) == sorted(SHIPPED)
    assert shipped["approach@1"].manifest.kind == "pd"
    assert shipped["approach@1"].path.name == "pd.py"
    classifier = store.get("segment_skills")
    assert classifier.ref == "segment_skills@7" and classifier.manifest.kind == "classifier"
    assert classifier.manifest.files["tree.pkl"] == sha256_file(classifier.path / "tree.pkl")


def test_registry_with_store_adds_learned_skills(store: SkillStore, tmp_path: Path) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    registry = registry_with_store(store)
    spec = registry.get("transport@1")
    assert spec.kind == "learned" and spec.entry_point == LEARNED_ENTRY_POINT
    assert spec.metadata["path"] == str(stored.path)
    # A zone_by_attribute goal resolves to an object pose: a pose skill takes it too.
    assert spec.goal_types == {"object_pose", "zone_by_attribute"}
    assert (spec.robots_min, spec.robots_max) == (2, 2)
    assert spec.signature_problems("object_pose", 2, 2) == []
    assert "approach@1" in registry and "segment_skills@7" not in registry
    assert registry.latest("transport").id == "transport@1"


def test_the_root_comes_from_the_argument_then_env_then_xdg(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setenv("LFDC_SKILLS", str(tmp_path / "env"))
    assert SkillStore().root == tmp_path / "env"
    assert SkillStore(tmp_path / "arg").root == tmp_path / "arg"
    monkeypatch.delenv("LFDC_SKILLS")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert default_root() == tmp_path / "xdg" / "lfdc" / "skills"
    monkeypatch.delenv("XDG_DATA_HOME")
    assert default_root() == Path.home() / ".local" / "share" / "lfdc" / "skills"


def test_store_errors_are_lfdc_errors() -> None:
    for cls in (SkillStoreError, SkillIntegrityError, SkillExistsError, UnsafeArchiveError):
        assert issubclass(cls, LfdcError)


def test_a_bare_name_resolves_to_the_newest_in_the_registry_too(
    store: SkillStore, tmp_path: Path
) -> None:
    for seed in (1, 2):
        store.add(assemble(tmp_path / f"b{seed}", seed), transport_manifest())
    registry = registry_with_store(store)
    assert registry.resolve("transport") == "transport@2" == store.resolve("transport")
    assert registry.resolve("transport@1") == "transport@1"
    assert registry.resolve("approach") == "approach@1"
    with pytest.raises(UnknownSkillError, match=r"unknown skill 'transport@3'.*'transport@2'"):
        registry.resolve("transport@3")
    with pytest.raises(UnknownSkillError, match="malformed skill id 'Transport'"):
        registry.resolve("Transport")


def test_add_keeps_hashes_a_save_returned_and_fills_in_the_rest(
    store: SkillStore, tmp_path: Path
) -> None:
    source = assemble(tmp_path / "b")
    (source / "classifier" / MANIFEST_FILE).write_text("{}\n")  # only the top one is the store's
    (source / MANIFEST_FILE).write_text("stale\n")
    saved = {"policy.npy": sha256_file(source / "policy.npy")}  # as a save() returns them
    stored = store.add(source, transport_manifest().model_copy(update={"files": saved}))
    assert sorted(stored.manifest.files) == [
        "classifier/classifier.json",
        "classifier/manifest.json",
        "policy.npy",
    ]
    assert store.get("transport@1").manifest == stored.manifest


def test_work_folders_of_dead_processes_are_swept(store: SkillStore, tmp_path: Path) -> None:
    store.root.mkdir(parents=True)
    stale = store.root / ".staging-dead"
    fresh = store.root / ".staging-busy"
    for folder in (stale, fresh):
        (folder / "skill").mkdir(parents=True)
    old = time.time() - STALE_WORK_FOLDER_S - 60
    os.utime(stale, (old, old))
    store.add(assemble(tmp_path / "b"), transport_manifest())
    assert not stale.exists() and fresh.exists()
    assert list(store.folders()) == ["transport@1"]


def test_a_store_that_cannot_be_written_is_one_line(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    store = SkillStore(blocker / "skills")
    with pytest.raises(SkillStoreError, match=r"cannot add skill 'transport': \[Errno 20\]"):
        store.add(assemble(tmp_path / "b"), transport_manifest())
    good = SkillStore(tmp_path / "skills")
    good.add(assemble(tmp_path / "b2"), transport_manifest())
    with pytest.raises(SkillStoreError, match=r"cannot export skill 'transport@1' to "):
        good.export("transport", blocker / "t.tar.gz")


def test_a_folder_shadowing_a_shipped_skill_is_not_listed(store: SkillStore) -> None:
    (store.root / "approach@1").mkdir(parents=True)
    (store.root / "approach@1" / MANIFEST_FILE).write_text(
        SkillManifest(name="approach", version=1, kind="learned").to_json()
    )
    assert [s.ref for s in store.list()].count("approach@1") == 1
    assert store.get("approach@1").read_only
    assert "shadowed by the skill of that name shipped" in store.damaged()["approach@1"]


def test_an_archive_with_other_metadata_under_a_stored_version_is_refused(
    store: SkillStore, tmp_path: Path
) -> None:
    stored = store.add(assemble(tmp_path / "b"), transport_manifest())
    edited = stored.manifest.model_copy(update={"metrics": {"success_rate": 1.0}})
    (stored.path / MANIFEST_FILE).write_text(edited.to_json())
    tar = store.export("transport@1", tmp_path / "t.tar.gz")
    (stored.path / MANIFEST_FILE).write_text(stored.manifest.to_json())
    with pytest.raises(SkillExistsError, match="already in"):
        store.import_(tar)
    assert store.get("transport@1").manifest.metrics == {"success_rate": 0.93}


MEMBER_PART = st.sampled_from(["transport@1", "a", "..", ".", "", "b.npy", "/"])


@settings(max_examples=60, deadline=None)
@given(names=st.lists(st.lists(MEMBER_PART, min_size=1, max_size=4), min_size=1, max_size=4))
def test_no_archive_member_lands_outside_the_store(tmp_path_factory, names) -> None:  # type: ignore[no-untyped-def]
    base = tmp_path_factory.mktemp("prop")
    members = [_file("/".join(parts)) for parts in names]
    tar = _tar_with(base, "x.tar.gz", _file("transport@1/manifest.json"), *members)
    store = SkillStore(base / "deep" / "skills")
    with contextlib.suppress(SkillStoreError):
        store.import_(tar)
    outside = [p for p in base.rglob("*") if base / "deep" not in p.parents and p != base / "deep"]
    assert outside == [base / "x.tar.gz"]
    assert store.folders() == {}  # manifest.json of 3 bytes of "x" never makes a skill
