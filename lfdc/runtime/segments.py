"""What the executor tracks per segment and reports back: states, runs, results, errors.

Kept apart from the loop in :mod:`lfdc.runtime.executor` so that reports can be read (the
CLI, ``lfdc eval``) without importing the simulator.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from lfdc.dsl.graph import Segment
from lfdc.errors import ExecutionError
from lfdc.runtime.binding import Binding
from lfdc.runtime.goals import GoalResolver
from lfdc.runtime.skill_runner import SkillRunner
from lfdc.sim.success import Rollout


@dataclass(frozen=True)
class ExecutorConfig:
    """Loop rate, retries and the watchdog's thresholds."""

    control_every: int = 4  # physics steps per tick: 15 Hz
    max_retries: int = 1
    hold_s: float = 3.0  # a holding segment is settled after this long held, references still
    collision_s: float = 1.5  # sustained contact with another body counts as a collision
    stall_s: float = 3.0  # executor-level stall: off target and moved less than stall_m
    stall_m: float = 0.004
    moved_m: float = 0.003  # an object "starts moving" once this far from where it was
    trail_step_m: float = 0.002
    extra_time_s: float = 30.0  # waiting for triggers, on top of the segments' timeouts
    # A robot unseen (camera sensing) is held still; this long unseen fails its segment.
    unseen_s: float = 2.5
    give_way: bool = True  # right of way between robots (lfdc.runtime.avoidance)
    keep_clear: bool = True  # waiting robots clear the way (lfdc.runtime.keep_clear)


class SegmentState(enum.Enum):
    """Where a segment is in its life."""

    WAITING = "waiting"
    RUNNING = "running"
    HOLDING = "holding"  # reached and holding a goal that lasts until the end
    DONE = "done"
    FAILED = "failed"


@dataclass
class SegmentRun:
    """One segment's run: its robots, skill, resolver, timing and what went wrong."""

    segment: Segment
    robots: list[int]
    state: SegmentState = SegmentState.WAITING
    holds_until_end: bool = False
    attempts: int = 0
    started_s: float | None = None
    attempt_started_s: float = 0.0
    ended_s: float | None = None
    held_since_s: float | None = None
    reached_s: float | None = None  # first time this attempt's goal held
    reason: str = ""
    runner: SkillRunner | None = None
    memory: dict[str, Any] = field(default_factory=dict)  # kept across the segment's retries
    resolver: GoalResolver | None = None

    @property
    def active(self) -> bool:
        return self.state in (SegmentState.RUNNING, SegmentState.HOLDING)


@dataclass(frozen=True)
class SegmentReport:
    """A segment's outcome, for tables and JSON."""

    id: str
    state: str
    robots: tuple[int, ...]
    attempts: int
    started_s: float | None
    ended_s: float | None
    reason: str


@dataclass(frozen=True)
class ExecutionResult:
    """What a run did: per-segment reports, the recorded rollout and the stop reason."""

    success: bool
    reason: str
    time_s: float
    segments: tuple[SegmentReport, ...]
    rollout: Rollout
    binding: Binding
    ticks: int = 0


class SegmentFailed(ExecutionError):
    """A segment failed after its retries; ``segment_id``, ``reason`` and ``result`` say more."""

    def __init__(self, segment_id: str, reason: str, result: ExecutionResult) -> None:
        self.segment_id = segment_id
        self.reason = reason
        self.result = result
        super().__init__(f"segment '{segment_id}' failed: {reason}")


__all__ = [
    "ExecutionResult",
    "ExecutorConfig",
    "SegmentFailed",
    "SegmentReport",
    "SegmentRun",
    "SegmentState",
]
