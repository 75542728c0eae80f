"""What a compile saw, for people: a debug video with tracks and keypoints, and a timeline."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np

from lfdc.compiler.compile import CompileResult
from lfdc.files import atomic_write_bytes

SKILL_COLOURS = {
    "approach": "tab:blue",
    "move_to_contact": "tab:green",
    "transport": "tab:purple",
    "rotate": "tab:pink",
    "detach": "tab:orange",
    "retreat": "tab:red",
    "idle": "lightgrey",
}


def write_timeline(result: CompileResult, path: str | os.PathLike[str]) -> Path:
    """Each demo robot's segments as coloured bars over time, keypoints as ticks."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sig = result.signals
    robots = list(sig.robot_ids)
    fig, ax = plt.subplots(figsize=(10, 1.0 + 0.5 * len(robots)))
    for row, rid in enumerate(robots):
        for seg in (s for s in result.segments if s.robot == rid):
            ax.broken_barh(
                [(seg.start / sig.fps, (seg.end - seg.start) / sig.fps)],
                (row - 0.35, 0.7),
                color=SKILL_COLOURS.get(seg.label, "black"),
            )
    for kp in result.task.keypoints:
        ax.axvline(kp.time_s, color="black", lw=0.6, alpha=0.6)
        ax.text(
            kp.time_s,
            len(robots) - 0.4,
            kp.type.split("_")[0],
            rotation=90,
            fontsize=6,
            va="bottom",
        )
    ax.set_yticks(range(len(robots)), [f"robot {r}" for r in robots])
    ax.set_xlabel("time (s)")
    ax.set_xlim(0, sig.frame_count / sig.fps)
    ax.set_ylim(-0.6, len(robots) + 0.6)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in SKILL_COLOURS.values()]
    ax.legend(
        handles,
        list(SKILL_COLOURS),
        ncol=7,
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.35),
        frameon=False,
    )
    ax.set_title(result.task.task)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
    return Path(path)


def _outlined(
    img: np.ndarray, text: str, at: tuple[int, int], colour: tuple[int, int, int]
) -> None:
    """Text with a dark outline, readable on the table and on coloured objects."""
    import cv2

    cv2.putText(img, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.4, (0, 0, 0), 2)
    cv2.putText(img, text, at, cv2.FONT_HERSHEY_SIMPLEX, 0.4, colour, 1)


def write_debug_video(
    result: CompileResult, video: str | os.PathLike[str], path: str | os.PathLike[str]
) -> Path:
    """The demo with robot ids, headings, object tracks (hollow and marked while an occluder
    hides them), current skills and keypoints drawn on."""
    import cv2

    from lfdc.compiler.vision.video import VideoReader

    tracks, sig = result.tracks, result.signals
    to_px = np.linalg.inv(tracks.homography)

    def px(x: float, y: float) -> tuple[int, int]:
        v = to_px @ np.array([x, y, 1.0])
        return round(v[0] / v[2]), round(v[1] / v[2])

    label_at: dict[int, list[str]] = {rid: ["idle"] * sig.frame_count for rid in sig.robot_ids}
    for seg in result.segments:
        label_at[seg.robot][seg.start : seg.end] = [seg.label] * (seg.end - seg.start)
    kp_frames = {kp.frame: kp for kp in result.task.keypoints}
    target = Path(path)
    tmp = target.with_name(f".{target.name}.tmp{target.suffix}")
    writer = cv2.VideoWriter(
        str(tmp), cv2.VideoWriter_fourcc(*"mp4v"), tracks.fps, tracks.image_size
    )
    banner, banner_left = "", 0
    try:
        with VideoReader(video) as reader:
            for f, frame in enumerate(reader.frames()):
                if f >= sig.frame_count:
                    break
                for obj in tracks.objects:
                    if obj.valid[f]:
                        # Hollow: held or bridged under an occluder, not seen.
                        fill = 1 if obj.occluded[f] else -1
                        cv2.circle(frame, px(obj.x[f], obj.y[f]), 4, (255, 255, 255), fill)
                        cv2.putText(
                            frame,
                            f"{obj.kind[:4]}{obj.track_id}{' hidden' if obj.occluded[f] else ''}",
                            px(obj.x[f] + 0.01, obj.y[f]),
                            cv2.FONT_HERSHEY_SIMPLEX,
                            0.35,
                            (255, 255, 255),
                            1,
                        )
                for robot in tracks.robots:
                    if not robot.valid[f]:
                        continue
                    x, y, th = robot.x[f], robot.y[f], robot.theta[f]
                    cv2.arrowedLine(
                        frame,
                        px(x, y),
                        px(x + 0.03 * np.cos(th), y + 0.03 * np.sin(th)),
                        (0, 255, 255),
                        1,
                        tipLength=0.4,
                    )
                    _outlined(frame, str(robot.robot_id), px(x + 0.015, y + 0.02), (255, 255, 0))
                # Skills in a panel: labels beside robots overlap when robots are close.
                for row, robot in enumerate(tracks.robots):
                    skill = label_at[robot.robot_id][f]
                    _outlined(
                        frame, f"robot {robot.robot_id}: {skill}", (8, 38 + 16 * row), (255, 255, 0)
                    )
                if f in kp_frames:
                    kp = kp_frames[f]
                    banner, banner_left = (
                        f"keypoint {kp.id}: {kp.type} {kp.event} {' '.join(kp.participants)}",
                        int(tracks.fps),
                    )
                if banner_left > 0:
                    cv2.putText(
                        frame, banner, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 255), 1
                    )
                    banner_left -= 1
                cv2.putText(
                    frame,
                    f"{f / tracks.fps:6.2f} s",
                    (8, frame.shape[0] - 8),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    0.4,
                    (255, 255, 255),
                    1,
                )
                writer.write(frame)
    finally:
        writer.release()
    os.replace(tmp, target)
    return target
