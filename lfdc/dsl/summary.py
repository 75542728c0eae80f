"""A readable summary of a task graph (rich tables), for ``lfdc inspect``."""

from __future__ import annotations

from rich.console import Console
from rich.table import Table

from lfdc.dsl.graph import TaskGraph


def _goal_text(goal: object) -> str:
    data = goal.model_dump(exclude={"type"}, exclude_defaults=True)  # type: ignore[attr-defined]
    inner = ", ".join(f"{k}={v}" for k, v in data.items())
    return f"{goal.type}({inner})"  # type: ignore[attr-defined]


def render_summary(task: TaskGraph, console: Console) -> None:
    """Print roles, entities, keypoints and segments of ``task``."""
    title = f"[bold]{task.task}[/bold]" + (f" ({task.family})" if task.family else "")
    if task.source:
        title += f" from {task.source.video}, {task.source.frame_count} frames at {task.source.fps:g} fps"
    console.print(title)
    if task.description:
        console.print(task.description)

    roles = Table(title="roles")
    for col in ("role", "robots", "demo robots", "description"):
        roles.add_column(col)
    for role in task.entities.roles:
        count = f"{role.robots.min}..{role.robots.max if role.robots.max is not None else 'any'}"
        roles.add_row(role.id, count, ", ".join(map(str, role.demo_robots)), role.description)
    console.print(roles)

    if task.entities.objects or task.entities.zones:
        things = Table(title="objects and zones")
        for col in ("id", "kind", "colour", "shape", "size"):
            things.add_column(col)
        for obj in task.entities.objects:
            things.add_row(
                obj.id, obj.kind, obj.colour or "any", obj.shape or "any", obj.size_class or "any"
            )
        for zone in task.entities.zones:
            things.add_row(zone.id, "zone", zone.colour or "any (per object)", "", "")
        console.print(things)

    if task.keypoints:
        kps = Table(title="interaction keypoints")
        for col in ("id", "frame", "time (s)", "type", "event", "participants"):
            kps.add_column(col)
        for kp in task.keypoints:
            kps.add_row(
                kp.id,
                str(kp.frame),
                f"{kp.time_s:.2f}",
                kp.type,
                kp.event,
                ", ".join(kp.participants),
            )
        console.print(kps)

    segs = Table(title="segments")
    for col in ("id", "roles", "skill", "from", "to", "goal"):
        segs.add_column(col)
    learned = {name for spec in task.learn for name in spec.segments}
    for seg in task.segments:
        skill = seg.skill + (" [yellow](to learn)[/yellow]" if seg.id in learned else "")
        segs.add_row(seg.id, ", ".join(seg.roles), skill, seg.start, seg.end, _goal_text(seg.goal))
    console.print(segs)
    console.print(f"{len(task.edges)} edges, {len(task.learn)} skills to learn")
