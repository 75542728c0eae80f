"""The skill registry: versioned ids, suggestions, signatures, lazy entry points."""

from __future__ import annotations

import subprocess
import sys

import pytest

from lfdc.errors import UnknownSkillError
from lfdc.skills_lib.registry import APRIORI_SKILLS, SkillRegistry, SkillSpec, default_registry


def test_apriori_skills_are_registered() -> None:
    reg = default_registry()
    assert reg.ids() == ["approach@1", "detach@1", "move_to_contact@1", "retreat@1"]
    assert {s.kind for s in reg} == {"pd"}


def test_unknown_id_suggests_the_nearest() -> None:
    reg = default_registry()
    with pytest.raises(
        UnknownSkillError, match=r"unknown skill 'aproach@1' \(did you mean 'approach@1'\?\)"
    ):
        reg.get("aproach@1")
    with pytest.raises(UnknownSkillError, match="malformed skill id 'approach'"):
        reg.get("approach")


def test_latest_version_and_duplicates() -> None:
    reg = SkillRegistry()
    for version in (1, 3, 2):
        reg.register(SkillSpec("push", version, "learned", "x:Y", frozenset({"object_pose"})))
    assert reg.latest("push").id == "push@3"
    with pytest.raises(ValueError, match="already registered"):
        reg.register(SkillSpec("push", 1, "learned", "x:Y", frozenset()))
    assert len(default_registry()) == len(APRIORI_SKILLS)  # registries are independent


def test_signature_problems_name_the_missing_feature() -> None:
    spec = SkillSpec(
        "push",
        1,
        "learned",
        "x:Y",
        frozenset({"object_pose"}),
        robots_min=2,
        robots_max=2,
        per_robot=False,
    )
    assert spec.signature_problems("object_pose", 2, 2) == []
    assert spec.signature_problems("formation_ring", 2, 2) == [
        "skill 'push@1' does not accept goal type 'formation_ring' (accepts: object_pose)"
    ]
    assert spec.signature_problems("object_pose", 1, 1) == [
        "skill 'push@1' needs at least 2 robot(s), the roles give at most 1"
    ]
    assert spec.signature_problems("object_pose", 3, None) == [
        "skill 'push@1' takes at most 2 robot(s), the roles need 3"
    ]


def test_importing_the_registry_loads_no_controller() -> None:
    code = (
        "import sys, lfdc.skills_lib.registry as r; r.default_registry();"
        "print(any(m.startswith(('lfdc.skills_lib.pd', 'torch', 'cv2', 'casadi', 'pymunk')) for m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_entity_kinds_name_what_a_skill_acts_on() -> None:
    detach = default_registry().get("detach@1")
    assert detach.entity_problem("box", "object") is None
    assert detach.entity_problem("goal", "zone") == (
        "skill 'detach@1' does not act on zone 'goal' (acts on: object)"
    )
    assert default_registry().get("approach@1").entity_problem("ring", "role") is None
