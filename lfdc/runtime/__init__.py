"""Execution: simulator, camera, planner, allocation and executor."""
