"""lfdc: teach a team of small mobile robots a task from one overhead video."""

__version__ = "0.1.0"
