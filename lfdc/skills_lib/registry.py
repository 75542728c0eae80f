"""The skill registry: versioned skill ids, their signatures and lazy entry points.

Modelled on Gymnasium's ``register``/``make``, but an object, so each test and each skill
store can have its own. A :class:`SkillSpec` declares what a skill supports (goal types,
robots per segment), the way unified-planning's engines declare problem kinds, so
``lfdc validate`` can say exactly which skill lacks which feature. Importing this module
imports no controller, torch or SB3: entry points load on :meth:`SkillRegistry.make`.
"""

from __future__ import annotations

import importlib
import re
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Literal

from lfdc.errors import UnknownSkillError
from lfdc.suggest import did_you_mean

if TYPE_CHECKING:
    from lfdc.skills_lib.base import Skill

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
