"""Checks before tick 0: a task whose skills are not all in the library never starts."""

from __future__ import annotations

from lfdc.dsl.checks import resolve_skill
from lfdc.dsl.graph import TaskGraph
from lfdc.errors import UnknownSkillError
from lfdc.skills_lib.registry import SkillRegistry


class UnlearnedSkillError(UnknownSkillError):
    """A skill the task lists under ``learn:`` is not in the library yet."""


def require_skills(task: TaskGraph, registry: SkillRegistry, task_file: str = "TASK.yaml") -> None:
    """Refuse, before tick 0, a task whose skills are not all in ``registry``: one line naming
    the first missing skill and, for a skill to learn, the command that learns it."""
    to_learn = {spec.skill for spec in task.learn}
    names_to_learn = {ref.split("@", 1)[0] for ref in to_learn}
    for seg in task.segments:
        if resolve_skill(seg.skill, registry) is not None:
            continue  # a bare name runs the newest version, as lfdc validate reports
        if seg.skill in to_learn or seg.skill in names_to_learn:
            name = seg.skill.split("@", 1)[0]
            raise UnlearnedSkillError(
                f"skill '{seg.skill}' (segment '{seg.id}') is not learned yet: run "
                f"'lfdc learn {task_file} --demos DIR --skill {name}'"
            )
        registry.resolve(seg.skill)  # raises UnknownSkillError with a did-you-mean


__all__ = ["UnlearnedSkillError", "require_skills"]
