"""One learned skill, two task files: the transport task and colour sorting both run the same
stored transport skill, and running them writes nothing to the store."""

from __future__ import annotations

import hashlib
from dataclasses import replace
from pathlib import Path

import pytest

from lfdc.dsl.taskfile import load_task, parse_task_text
from lfdc.runtime.executor import Executor
from lfdc.runtime.trial import run_trial
from lfdc.sim.generate import generate_scene
from lfdc.skills_lib.learned.learn import train
from lfdc.skills_lib.learned.skill import LearnedSkill
from lfdc.skills_lib.learned.skill_folder import store_skill
from lfdc.skills_lib.learned.spec import contact_spec, learn_entries
from lfdc.skills_lib.store import SkillStore, registry_with_store
from tests.runtime.test_learned_transport import UNTRAINED

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def without_learn(path: Path, old: str, new: str) -> str:
    """The example task file with its ``learn:`` list gone and ``old`` skill refs made ``new``."""
    text = path.read_text()
    return text[: text.index("\nlearn:")].replace(f"skill: {old}\n", f"skill: {new}\n") + "\n"


def store_digest(root: Path) -> str:
    """One sha256 over every file's path and bytes in the store."""
    digest = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.is_file()):
        digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> SkillStore:
    root = tmp_path_factory.mktemp("skills")
    task = load_task(EXAMPLES / "object_transport.yaml").task
    result = train(contact_spec(task, learn_entries(task)[0]), replace(UNTRAINED), root / ".runs")
    skills = SkillStore(root / "store", shipped=False)
    store_skill(result, skills, "transport", 1)
    return skills


def test_one_learned_skill_runs_in_a_transport_and_a_sorting_task(store: SkillStore) -> None:
    before = store_digest(store.root)
    registry = registry_with_store(store)
    # The transport task names the skill bare (the newest), the sorting task pins it.
    transport = parse_task_text(
        without_learn(EXAMPLES / "object_transport.yaml", "transport@1", "transport")
    )
    sorting = parse_task_text(
        without_learn(EXAMPLES / "colour_sorting.yaml", "transport@1", "transport@1")
    )
    assert transport.problems(registry) == [] and sorting.problems(registry) == []
    folders = set()
    for doc in (transport, sorting):
        refs = {registry.resolve(s.skill) for s in doc.task.segments if s.label == "transport"}
        assert refs == {"transport@1"}
        folders.add(registry.get("transport@1").metadata["path"])
    assert folders == {str(store.root / "transport@1")}

    ran: dict[str, set[str]] = {"transport": set(), "sorting": set()}

    def seen(name: str):  # type: ignore[no-untyped-def]
        def on_tick(executor: Executor) -> None:
            for run in executor.runs.values():
                if run.runner is not None and isinstance(run.runner.skill, LearnedSkill):
                    ran[name].add(str(run.runner.skill.folder))

        return on_tick

    result = run_trial(
        transport.task,
        generate_scene("object_transport", 3),
        registry=registry,
        sensing="state",
        on_tick=seen("transport"),
    )
    assert result.outcome == "success", result.reason
    # Sorting: the first object's cycle, pushed by the same stored skill into its colour's zone.
    # Scene 0's objects are all discs: two robots fit behind a disc, not behind the 4.5-5.5 cm
    # face of a sorting box (the contact planner refuses that face for two robots).
    segs = [s for s in sorting.task.segments if s.id.endswith("_1")]
    ids = {s.id for s in segs}
    first = sorting.task.model_copy(
        update={
            "segments": segs,
            "edges": [e for e in sorting.task.edges if e.source in ids and e.target in ids],
        }
    )
    result = run_trial(
        first,
        generate_scene("colour_sorting", 0),
        registry=registry,
        sensing="state",
        on_tick=seen("sorting"),
    )
    states = {s["id"]: s["state"] for s in result.segments}
    assert states["s_transport_1"] == "done", (result.reason, states)
    assert ran["transport"] == ran["sorting"] == {str(store.root / "transport@1")}
    assert store_digest(store.root) == before  # nothing was trained or written


def test_lfdc_run_says_which_version_a_bare_name_runs(store: SkillStore, tmp_path: Path) -> None:
    import subprocess
    import sys

    task_file = tmp_path / "transport.yaml"
    task_file.write_text(
        without_learn(EXAMPLES / "object_transport.yaml", "transport@1", "transport")
    )
    before = store_digest(store.root)
    proc = subprocess.run(
        [sys.executable, "-m", "lfdc", "run", str(task_file), "--seed", "3", "--quiet",
         "--sensing", "state", "--skills", str(store.root)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "s_transport: skill 'transport' resolves to transport@1" in proc.stderr
    assert store_digest(store.root) == before
