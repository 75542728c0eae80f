"""check_skill over every registered skill, and the rules it enforces (Gymnasium's checker idea)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import ClassVar

import numpy as np
import pytest

from lfdc.skills_lib.base import Observation, Skill, SkillTarget, Status, WheelCommand
from lfdc.skills_lib.checker import SkillCheckError, check_skill
from lfdc.skills_lib.registry import default_registry

REGISTRY = default_registry()


@pytest.mark.parametrize("ref", REGISTRY.ids())
def test_every_registered_skill_passes_the_checker(ref: str) -> None:
    check_skill(REGISTRY.make(ref))


class Faulty(Skill):
    """A skill that breaks one rule, chosen by ``fault``."""

    skill_id: ClassVar[str] = "faulty"
    fault: ClassVar[str] = ""

    def initialise(self, robots: Sequence[int], targets: Mapping[int, SkillTarget]) -> None:
        self.robots = list(robots)
        self.rng = np.random.default_rng()

    def update(self, observation: Observation) -> tuple[Status, dict[int, WheelCommand]]:
        commands = {r: (0.05, 0.05) for r in self.robots}
        if self.fault == "missing":
            commands.pop(self.robots[-1])
        elif self.fault == "too_fast":
            commands[self.robots[0]] = (1.0, 1.0)
        elif self.fault == "nan":
            commands[self.robots[0]] = (float("nan"), 0.0)
        elif self.fault == "silent_failure":
            return Status.FAILURE, commands
        elif self.fault == "random":
            commands[self.robots[0]] = (float(self.rng.uniform(-0.1, 0.1)), 0.0)
        return Status.RUNNING, commands


@pytest.mark.parametrize(
    ("fault", "message"),
    [
        ("missing", "commanded robots"),
        ("too_fast", "beyond the 0.15 m/s wheel limit"),
        ("nan", "the command"),
        ("silent_failure", "without saying why"),
        ("random", "not deterministic"),
    ],
)
def test_the_checker_names_what_a_skill_gets_wrong(fault: str, message: str) -> None:
    Faulty.fault = fault
    with pytest.raises(SkillCheckError, match=message):
        check_skill(Faulty())
