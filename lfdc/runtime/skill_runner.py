"""The skill runner: owns one skill's lifecycle in one segment, as py_trees' ``tick()`` does.

The executor never calls a skill's hooks itself. A runner calls ``initialise`` when an
attempt starts, ``update`` every tick, and ``terminate`` exactly once per attempt, however the
attempt ends: the skill's own success or failure, the executor's timeout, a retry
(preemption), the end of the trial, or an exception in the skill (terminated with FAILURE,
then re-raised: an exception is a bug and shows its traceback).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

from lfdc.skills_lib.base import Observation, Skill, SkillTarget, Status, WheelCommand


class SkillRunner:
    """Runs ``skill`` for one segment; ``active`` between :meth:`start` and :meth:`stop`."""

    def __init__(self, skill: Skill, segment_id: str) -> None:
        self.skill = skill
        self.segment_id = segment_id
        self.active = False
        self.last_status: Status | None = None

    def start(self, robots: Sequence[int], targets: Mapping[int, SkillTarget]) -> None:
        """A new attempt: an attempt still running is stopped first (preempted)."""
        self.stop(Status.INVALID)
        self.skill.failure_reason = None
        self.skill.initialise(robots, targets)
        self.active = True
        self.last_status = Status.RUNNING

    def retarget(self, targets: Mapping[int, SkillTarget]) -> None:
        self._guarded(lambda: self.skill.retarget(targets))

    def tick(self, observation: Observation) -> tuple[Status, dict[int, WheelCommand]]:
        """One ``update``; the attempt stays open until :meth:`stop` (a holding segment keeps
        ticking a skill that has succeeded)."""
        if not self.active:
            raise RuntimeError(f"segment '{self.segment_id}': tick before start or after stop")
        status, commands = self._guarded(lambda: self.skill.update(observation))
        self.last_status = status
        return status, commands

    def failure_reason(self) -> str:
        """Why the skill failed, in its words, or a generic line when it gave none."""
        return self.skill.failure_reason or f"skill '{self.skill.skill_id}' failed"

    def stop(self, status: Status) -> None:
        """End the attempt with ``status`` (calls ``terminate`` once; no-op when not active)."""
        if not self.active:
            return
        self.active = False
        self.skill.terminate(status)

    def _guarded(self, call):  # type: ignore[no-untyped-def]
        try:
            return call()
        except BaseException:
            self.stop(Status.FAILURE)
            raise
