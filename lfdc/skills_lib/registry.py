"""The skill registry: versioned skill ids, their signatures and lazy entry points.

Modelled on Gymnasium's ``register``/``make``, but an object, so each test and each skill
store can have its own. A :class:`SkillSpec` declares what a skill supports (goal types,
robots per segment), the way unified-planning's engines declare problem kinds, so
``lfdc validate`` can say exactly which skill lacks which feature. Importing this module
imports no controller, torch or SB3: entry points load on :meth:`SkillRegistry.make`.
"""

from __future__ import annotations

import importlib
import json
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from lfdc.errors import UnknownSkillError
from lfdc.suggest import did_you_mean

if TYPE_CHECKING:
    from lfdc.skills_lib.base import Skill
    from lfdc.skills_lib.manifest import SkillManifest, StoredSkill

SKILL_REF = re.compile(r"^(?P<name>[a-z][a-z0-9_]*)@(?P<version>[0-9]+)$")


@dataclass(frozen=True)
class SkillSpec:
    """What a skill is and what it accepts.

    ``per_robot`` skills run one controller per robot (approach); team skills take all the
    segment's robots at once (a learned transport). ``robots_max=None`` means no limit.
    """

    name: str
    version: int
    kind: Literal["pd", "learned"]
    entry_point: str
    goal_types: frozenset[str]
    robots_min: int = 1
    robots_max: int | None = None
    # Kinds of entity (object, zone, role, frame, table) the goal may name; None: any.
    entity_kinds: frozenset[str] | None = None
    per_robot: bool = True
    description: str = ""
    metadata: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    @property
    def id(self) -> str:
        return f"{self.name}@{self.version}"

    def entity_problem(self, name: str, kind: str) -> str | None:
        """Why this skill cannot act on entity ``name`` of ``kind`` (None: it can)."""
        if self.entity_kinds is None or kind in self.entity_kinds:
            return None
        accepted = ", ".join(sorted(self.entity_kinds))
        return f"skill '{self.id}' does not act on {kind} '{name}' (acts on: {accepted})"

    def signature_problems(
        self, goal_type: str, robots_min: int, robots_max: int | None
    ) -> list[str]:
        """Why this skill cannot run a segment with that goal and robot count (empty: it can)."""
        problems = []
        if goal_type not in self.goal_types:
            accepted = ", ".join(sorted(self.goal_types))
            problems.append(
                f"skill '{self.id}' does not accept goal type '{goal_type}' (accepts: {accepted})"
            )
        if robots_max is not None and robots_max < self.robots_min:
            problems.append(
                f"skill '{self.id}' needs at least {self.robots_min} robot(s), the roles give at most {robots_max}"
            )
        if self.robots_max is not None and robots_min > self.robots_max:
            problems.append(
                f"skill '{self.id}' takes at most {self.robots_max} robot(s), the roles need {robots_min}"
            )
        return problems


def parse_skill_ref(ref: str) -> tuple[str, int]:
    """``'approach@1'`` -> ``('approach', 1)``."""
    match = SKILL_REF.match(ref)
    if not match:
        raise UnknownSkillError(
            f"malformed skill id '{ref}' (expected name@version, e.g. approach@1)"
        )
    return match["name"], int(match["version"])


class SkillRegistry:
    """Skill specs by id; :meth:`make` imports and builds the skill only when needed."""

    def __init__(self, specs: Iterable[SkillSpec] = ()) -> None:
        self._specs: dict[str, SkillSpec] = {}
        for spec in specs:
            self.register(spec)

    def register(self, spec: SkillSpec, *, replace: bool = False) -> None:
        if spec.id in self._specs and not replace:
            raise ValueError(f"skill '{spec.id}' is already registered")
        self._specs[spec.id] = spec

    def __contains__(self, ref: object) -> bool:
        return ref in self._specs

    def __iter__(self) -> Iterator[SkillSpec]:
        return iter(sorted(self._specs.values(), key=lambda s: (s.name, s.version)))

    def __len__(self) -> int:
        return len(self._specs)

    def ids(self) -> list[str]:
        return [spec.id for spec in self]

    def suggestion(self, ref: str) -> str:
        """A ``" (did you mean 'x'?)"`` hint for an unknown id, or ``""``."""
        hint = did_you_mean(ref, self.ids())
        if not hint:
            name = ref.split("@", 1)[0]
            versions = [s.id for s in self if s.name == name]
            hint = f" (did you mean '{versions[-1]}'?)" if versions else ""
        return hint

    def get(self, ref: str) -> SkillSpec:
        try:
            return self._specs[ref]
        except KeyError:
            parse_skill_ref(ref)
            raise UnknownSkillError(f"unknown skill '{ref}'{self.suggestion(ref)}") from None

    def latest(self, name: str) -> SkillSpec:
        """The highest version registered under ``name``."""
        versions = [s for s in self if s.name == name]
        if not versions:
            raise UnknownSkillError(f"unknown skill '{name}'{self.suggestion(name + '@1')}")
        return versions[-1]

    def resolve(self, ref: str) -> str:
        """The id ``ref`` means: ``name@version`` itself, or for a bare ``name`` its newest.

        ``lfdc validate`` reports this for a task file naming a skill without a version.
        """
        if "@" in ref:
            return self.get(ref).id
        if not SKILL_REF.match(f"{ref}@1"):
            raise UnknownSkillError(f"malformed skill id '{ref}' (expected name or name@version)")
        return self.latest(ref).id

    def make(self, ref: str, **resources: Any) -> Skill:
        """Import the entry point, build the skill and call its ``setup`` with its spec.

        PD and learned skills are made alike: a learned skill finds its stored files through
        ``spec.metadata`` in ``setup``.
        """
        from lfdc.skills_lib.base import Skill

        spec = self.get(ref)
        module_name, _, attr = spec.entry_point.partition(":")
        factory = getattr(importlib.import_module(module_name), attr)
        skill = factory()
        if not isinstance(skill, Skill):
            raise TypeError(
                f"skill '{ref}': {spec.entry_point} made a {type(skill).__name__}, not a Skill"
            )
        skill.setup(spec=spec, **resources)
        return skill


APRIORI_SKILLS: tuple[SkillSpec, ...] = (
    SkillSpec(
        name="approach",
        version=1,
        kind="pd",
        entry_point="lfdc.skills_lib.pd:Approach",
        goal_types=frozenset({"relative_pose", "formation_ring", "formation_line", "contact"}),
        description="drive to a target zone around an object or another robot",
    ),
    SkillSpec(
        name="move_to_contact",
        version=1,
        kind="pd",
        entry_point="lfdc.skills_lib.pd:MoveToContact",
        goal_types=frozenset({"contact"}),
        description="creep forward until touching the object at the planned contact point",
    ),
    SkillSpec(
        name="detach",
        version=1,
        kind="pd",
        entry_point="lfdc.skills_lib.pd:Detach",
        goal_types=frozenset({"clearance"}),
        entity_kinds=frozenset({"object"}),
        description="back off the object a short distance",
    ),
    SkillSpec(
        name="retreat",
        version=1,
        kind="pd",
        entry_point="lfdc.skills_lib.pd:Retreat",
        goal_types=frozenset({"clearance", "relative_pose"}),
        description="withdraw from the object's vicinity",
    ),
)


def default_registry() -> SkillRegistry:
    """A fresh registry holding the four apriori skills."""
    return SkillRegistry(APRIORI_SKILLS)


LEARNED_ENTRY_POINT = "lfdc.skills_lib.learned.skill:LearnedSkill"
# Goals that the runtime resolves to an object pose (lfdc.runtime.contact_goals).
ZONE_GOALS_AS_POSES = frozenset({"zone_by_attribute"})
# The segment classifiers shipped in the package (lfdc.compiler.classifier reads them here).
SHIPPED_CLASSIFIERS = Path(__file__).resolve().parent / "classifiers"
CLASSIFIER_MODEL_FILE = "tree.pkl"  # lfdc.compiler.classifier.MODEL_FILE
_PACKAGE_ROOT = Path(__file__).resolve().parents[1]


def _module_file(entry_point: str) -> Path:
    """The source file of an entry point's module, found without importing it."""
    module = entry_point.partition(":")[0]
    return _PACKAGE_ROOT.joinpath(*module.split(".")[1:]).with_suffix(".py")


def _pd_manifest(spec: SkillSpec) -> SkillManifest:
    from lfdc.skills_lib.manifest import SkillManifest, SkillSignature, library_versions

    return SkillManifest(
        name=spec.name,
        version=spec.version,
        kind="pd",
        description=spec.description,
        signature=SkillSignature(
            goal_types=sorted(spec.goal_types),
            robots_min=spec.robots_min,
            robots_max=spec.robots_max,
            entity_kinds=sorted(spec.entity_kinds) if spec.entity_kinds is not None else None,
            per_robot=spec.per_robot,
        ),
        library_versions={"lfdc": library_versions().get("lfdc", "")},
        details={"entry_point": spec.entry_point},
    )


def _classifier_manifest(folder: Path) -> SkillManifest | None:
    """The segment classifier's own manifest, in the store's terms (None: unreadable)."""
    from lfdc.skills_lib.manifest import SkillManifest

    try:
        own = json.loads((folder / "manifest.json").read_text(encoding="utf-8"))
        return SkillManifest(
            name=own["name"],
            version=int(own["version"]),
            kind="classifier",
            description=str(own.get("kind", "segment classifier")),
            metrics={
                "training_accuracy": own.get("training_accuracy"),
                "training_counts": own.get("training_counts", {}),
            },
            library_versions={
                "lfdc": str(own.get("lfdc_version", "")),
                "scikit-learn": str(own.get("sklearn_version", "")),
            },
            details={
                "labels": own.get("labels", []),
                "features": len(own.get("features", [])),
                "sources": len(own.get("sources", [])),
                "seed": own.get("seed"),
            },
            files={CLASSIFIER_MODEL_FILE: own["sha256"]},
        )
    except (OSError, ValueError, KeyError, TypeError):
        return None  # lfdc.compiler.classifier.load says what is wrong when it is used


def shipped_skills() -> list[StoredSkill]:
    """The read-only skills that come with lfdc: the PD skills and the segment classifiers."""
    from lfdc.skills_lib.manifest import StoredSkill

    skills = [
        StoredSkill(
            spec.name, spec.version, _module_file(spec.entry_point), _pd_manifest(spec), True
        )
        for spec in APRIORI_SKILLS
    ]
    for folder in sorted(SHIPPED_CLASSIFIERS.glob("*@*")):
        manifest = _classifier_manifest(folder)
        if manifest is not None and manifest.version is not None and folder.name == manifest.ref:
            skills.append(StoredSkill(manifest.name, manifest.version, folder, manifest, True))
    return skills


def learned_spec(skill: StoredSkill) -> SkillSpec:
    """The registry entry for a stored learned skill; :meth:`SkillRegistry.make` builds it."""
    sig = skill.manifest.signature
    goal_types = set(sig.goal_types)
    if "object_pose" in goal_types:
        # A zone_by_attribute goal resolves to an object pose (the centre of the zone of the
        # object's colour), so a skill that pushes an object to a pose sorts it too.
        goal_types |= ZONE_GOALS_AS_POSES
    return SkillSpec(
        name=skill.name,
        version=skill.version,
        kind="learned",
        entry_point=LEARNED_ENTRY_POINT,
        goal_types=frozenset(goal_types),
        robots_min=sig.robots_min,
        robots_max=sig.robots_max,
        entity_kinds=frozenset(sig.entity_kinds) if sig.entity_kinds is not None else None,
        per_robot=sig.per_robot,
        description=skill.manifest.description,
        metadata={"path": str(skill.path), "ref": skill.ref, "manifest": skill.manifest},
    )
