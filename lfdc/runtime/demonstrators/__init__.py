"""Scripted teleoperators for the five paper tasks, and the recorder of their videos."""

from __future__ import annotations

from lfdc.runtime.demonstrators.record import DemoRun, TruthRecorder, record_demo, run_demo
from lfdc.runtime.demonstrators.tasks import DEMONSTRATORS
from lfdc.runtime.scene import TASK_FAMILIES

__all__ = ["DEMONSTRATORS", "TASK_FAMILIES", "DemoRun", "TruthRecorder", "record_demo", "run_demo"]
