"""``lfdc skills`` as a user runs it: tables, JSON, exit codes and one-line errors."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
import tarfile
from pathlib import Path

import pytest

from lfdc.skills_lib.manifest import MANIFEST_FILE, sha256_file
from lfdc.skills_lib.store import SkillStore
from tests.skills_lib.test_store import SHIPPED, assemble, transport_manifest


def lfdc(*args: str, store: Path | None = None) -> subprocess.CompletedProcess[str]:
    env = dict(os.environ, COLUMNS="250")
    env.pop("LFDC_SKILLS", None)
    if store is not None:
        env["LFDC_SKILLS"] = str(store)
    return subprocess.run(
        [sys.executable, "-m", "lfdc", *args], capture_output=True, text=True, env=env
    )


def one_line_error(proc: subprocess.CompletedProcess[str]) -> str:
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("error: ")
    return line


@pytest.fixture
def store(tmp_path: Path) -> SkillStore:
    """A store with transport@1 and transport@2, built the way `lfdc learn` adds skills."""
    skills = SkillStore(tmp_path / "skills")
    for seed in (1, 2):
        skills.add(assemble(tmp_path / f"built{seed}", seed), transport_manifest())
    return skills


def test_list_shows_stored_and_shipped_skills(store: SkillStore) -> None:
    proc = lfdc("skills", "list", store=store.root)
    assert proc.returncode == 0, proc.stderr
    for word in ("transport@1", "transport@2 (newest)", "approach@1", "segment_skills@7"):
        assert word in proc.stdout
    assert "shipped" in proc.stdout and "success_rate 0.93" in proc.stdout
    report = json.loads(lfdc("skills", "list", "--json", store=store.root).stdout)
    assert report["store"] == str(store.root)
    by_ref = {r["ref"]: r for r in report["skills"]}
    assert sorted(by_ref) == sorted([*SHIPPED, "transport@1", "transport@2"])
    assert by_ref["transport@2"]["newest"] and not by_ref["transport@1"]["newest"]
    assert by_ref["approach@1"]["read_only"] and not by_ref["transport@1"]["read_only"]
    assert {r["status"] for r in report["skills"]} == {"ok"}


def test_the_skills_option_wins_over_the_environment(store: SkillStore, tmp_path: Path) -> None:
    empty = tmp_path / "empty"
    report = json.loads(
        lfdc("skills", "list", "--json", "--skills", str(empty), store=store.root).stdout
    )
    assert report["store"] == str(empty)
    assert sorted(r["ref"] for r in report["skills"]) == sorted(SHIPPED)
    assert not empty.exists()  # listing writes nothing


def test_show_resolves_a_bare_name_to_the_newest(store: SkillStore) -> None:
    proc = lfdc("skills", "show", "transport", store=store.root)
    assert proc.returncode == 0, proc.stderr
    assert "'transport' resolves to transport@2 (the newest)" in proc.stdout
    assert "policy.npy" in proc.stdout and "object_pose" in proc.stdout
    report = json.loads(lfdc("skills", "show", "transport@1", "--json", store=store.root).stdout)
    assert report["ref"] == "transport@1" and report["read_only"] is False
    assert report["manifest"] == store.get("transport@1").manifest.model_dump(mode="json")
    shipped = json.loads(lfdc("skills", "show", "segment_skills", "--json").stdout)
    assert shipped["ref"] == "segment_skills@7" and shipped["read_only"] is True


def test_show_names_an_unknown_skill_and_the_nearest(store: SkillStore) -> None:
    line = one_line_error(lfdc("skills", "show", "transprt@2", store=store.root))
    assert "unknown skill 'transprt@2'" in line and "did you mean 'transport@2'" in line


def test_a_tampered_skill_is_refused_by_show_and_flagged_by_list(store: SkillStore) -> None:
    policy = store.root / "transport@2" / "policy.npy"
    expected = sha256_file(policy)
    policy.write_bytes(policy.read_bytes()[:-8])
    line = one_line_error(lfdc("skills", "show", "transport", store=store.root))
    assert f"{policy}: sha256 differs (expected {expected}, actual {sha256_file(policy)}" in line
    (store.root / "transport@1" / MANIFEST_FILE).unlink()
    report = json.loads(lfdc("skills", "list", "--json", store=store.root).stdout)
    (damaged,) = [r for r in report["skills"] if r["status"] == "damaged"]
    assert damaged["ref"] == "transport@2" and "sha256 differs" in damaged["problems"][0]
    assert report["damaged"][0]["ref"] == "transport@1"
    assert "manifest.json: missing" in report["damaged"][0]["problem"]
    table = lfdc("skills", "list", store=store.root).stdout
    assert table.count("damaged:") == 2


def test_rm_removes_one_version_and_refuses_the_rest(store: SkillStore) -> None:
    proc = lfdc("skills", "rm", "transport@2", store=store.root)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"removed transport@2 from {store.root}"
    assert list(store.folders()) == ["transport@1"]
    assert "'transport' alone means the newest, 'transport@1'" in one_line_error(
        lfdc("skills", "rm", "transport", store=store.root)
    )
    assert "ships with lfdc (read-only)" in one_line_error(
        lfdc("skills", "rm", "approach@1", store=store.root)
    )
    assert "unknown skill 'transport@9'" in one_line_error(
        lfdc("skills", "rm", "transport@9", store=store.root)
    )


def test_export_then_import_elsewhere_never_overwrites(store: SkillStore, tmp_path: Path) -> None:
    tar = tmp_path / "t.tar.gz"
    proc = lfdc("skills", "export", "transport", "-o", str(tar), store=store.root)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"wrote {tar} (transport@2, 2 files)"
    other = SkillStore(tmp_path / "other")
    proc = lfdc("skills", "import", str(tar), "--skills", str(other.root))
    assert proc.stdout.strip() == f"imported transport@2 into {other.root}"
    assert other.get("transport@2").manifest == store.get("transport@2").manifest
    proc = lfdc("skills", "import", str(tar), "--skills", str(other.root))
    assert proc.returncode == 0 and "identical files); nothing written" in proc.stdout
    # The same version with other files: refused, and the stored one is untouched.
    store.remove("transport@2")
    store.add(assemble(tmp_path / "built9", 9), transport_manifest(version=2))
    lfdc("skills", "export", "transport@2", "-o", str(tar), store=store.root)
    line = one_line_error(lfdc("skills", "import", str(tar), "--skills", str(other.root)))
    assert "'transport@2' is already in" in line and "--new-version" in line
    proc = lfdc("skills", "import", str(tar), "--new-version", "--skills", str(other.root))
    assert proc.stdout.strip() == f"imported transport@3 into {other.root}"
    assert other.get("transport@3").manifest.files == store.get("transport@2").manifest.files
    assert "ships with lfdc" in one_line_error(
        lfdc("skills", "export", "approach", "-o", str(tmp_path / "a.tar.gz"))
    )


def test_import_refuses_an_unsafe_archive(tmp_path: Path) -> None:
    tar = tmp_path / "evil.tar.gz"
    with tarfile.open(tar, "w:gz") as out:
        for name in ("transport@1/manifest.json", "transport@1/../../escaped"):
            info = tarfile.TarInfo(name)
            info.size = 2
            out.addfile(info, io.BytesIO(b"{}"))
    line = one_line_error(lfdc("skills", "import", str(tar), store=tmp_path / "s"))
    assert line == (f"error: {tar}: member 'transport@1/../../escaped': path with '..'; refused")
    assert not (tmp_path / "escaped").exists()
    assert "not a readable skill archive" in one_line_error(
        lfdc("skills", "import", str(tmp_path / "s"), store=tmp_path / "s")
    )


def test_two_imports_at_once_each_get_a_version(store: SkillStore, tmp_path: Path) -> None:
    tar = store.export("transport@2", tmp_path / "t.tar.gz")
    env = dict(os.environ, LFDC_SKILLS=str(store.root))
    cmd = [sys.executable, "-m", "lfdc", "skills", "import", str(tar), "--new-version"]
    procs = [subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    outs = sorted(p.communicate(timeout=60)[0].strip() for p in procs)
    assert [p.returncode for p in procs] == [0, 0]
    assert outs == [f"imported transport@{v} into {store.root}" for v in (3, 4)]
    assert store.versions("transport") == [1, 2, 3, 4]
    assert store.get("transport@4").manifest.files == store.get("transport@2").manifest.files
