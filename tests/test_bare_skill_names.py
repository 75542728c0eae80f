"""A task file may name a skill without its version: the newest in the library runs, and
``lfdc validate`` says which one that is."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from lfdc.dsl.checks import bare_skill_resolutions
from lfdc.dsl.taskfile import load_task, parse_task_text
from lfdc.errors import UnknownSkillError
from lfdc.runtime.preflight import require_skills
from lfdc.skills_lib.store import SkillStore, registry_with_store
from tests.skills_lib.test_store import assemble, transport_manifest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "object_transport.yaml"


def bare_transport_text(skill: str = "transport") -> str:
    """The example transport task with its push naming ``skill`` and nothing left to learn."""
    text = EXAMPLE.read_text()
    text = text.replace("skill: transport@1\n    start:", f"skill: {skill}\n    start:")
    return text[: text.index("\nlearn:")] + "\n"


@pytest.fixture
def store(tmp_path: Path) -> SkillStore:
    skills = SkillStore(tmp_path / "skills", shipped=False)
    manifest = transport_manifest()
    # As lfdc learn stores a transport skill: it pushes an object towards a zone.
    signature = manifest.signature.model_copy(update={"entity_kinds": ["object", "zone"]})
    for seed in (1, 2, 3):
        skills.add(
            assemble(tmp_path / f"built{seed}", seed),
            manifest.model_copy(update={"signature": signature}),
        )
    return skills


def lfdc(*args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "LFDC_SKILLS"}
    return subprocess.run(
        [sys.executable, "-m", "lfdc", *args], capture_output=True, text=True, cwd=ROOT, env=env
    )


def test_validate_says_which_version_a_bare_name_resolves_to(
    store: SkillStore, tmp_path: Path
) -> None:
    task_file = tmp_path / "transport.yaml"
    task_file.write_text(bare_transport_text())
    proc = lfdc("validate", "--skills", str(store.root), str(task_file))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    lines = proc.stdout.splitlines()
    assert lines == ["s_transport: skill 'transport' resolves to transport@3", f"{task_file}: ok"]
    proc = lfdc("validate", "--json", "--skills", str(store.root), str(task_file))
    report = json.loads(proc.stdout)
    assert report["ok"] and report["resolved_skills"] == [
        {"segment": "s_transport", "skill": "transport", "resolves_to": "transport@3"}
    ]


def test_a_bare_name_not_in_the_library_is_one_problem_with_a_suggestion(
    store: SkillStore, tmp_path: Path
) -> None:
    task_file = tmp_path / "typo.yaml"
    task_file.write_text(bare_transport_text("tranport"))
    proc = lfdc("validate", "--skills", str(store.root), str(task_file))
    assert proc.returncode == 1
    assert "unknown skill 'tranport' (did you mean 'transport'?)" in proc.stdout
    assert f"{task_file}:" in proc.stdout and "segments[2].skill" in proc.stdout


def test_a_pinned_version_is_kept_and_reported_as_nothing_to_resolve(
    store: SkillStore, tmp_path: Path
) -> None:
    task_file = tmp_path / "pinned.yaml"
    task_file.write_text(bare_transport_text("transport@2"))
    proc = lfdc("validate", "--skills", str(store.root), str(task_file))
    assert proc.returncode == 0, proc.stdout
    assert proc.stdout.splitlines() == [f"{task_file}: ok"]


def test_run_resolves_a_bare_name_as_validate_does(store: SkillStore) -> None:
    task = parse_task_text(bare_transport_text()).task
    registry = registry_with_store(store)
    assert bare_skill_resolutions(task, registry) == [("s_transport", "transport", "transport@3")]
    require_skills(task, registry)  # the check lfdc run and eval make before tick 0
    assert registry.resolve("transport") == "transport@3"
    empty = registry_with_store(SkillStore(store.root.parent / "empty", shipped=False))
    with pytest.raises(UnknownSkillError, match="unknown skill 'transport'"):
        require_skills(task, empty)


def test_the_examples_still_name_every_skill_with_its_version() -> None:
    for path in sorted((ROOT / "examples").glob("*.yaml")):
        assert all("@" in s.skill for s in load_task(path).task.segments), path
