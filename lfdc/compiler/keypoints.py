"""Interaction keypoints: the frames where an interaction begins, ends or is triggered.

Four kinds, as in the paper: object-robot (phi), object-object (psi, including an object
entering a goal zone), robot-robot proximity (omega), and behaviour triggers (an artefact
appears, leaves, starts or stops moving). Each comes from a debounced signal of
:mod:`lfdc.compiler.signals`, so each change of state is exactly one keypoint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lfdc.compiler.signals import Signals
from lfdc.compiler.tracks import lead_in_frames

KeypointType = str  # object_robot | object_object | robot_robot | behaviour_trigger


@dataclass(frozen=True)
class DemoKeypoint:
    """A keypoint found in a demo. Participants: ``robot:<id>``, ``object:<k>``, ``zone:<z>``."""

    frame: int
    type: KeypointType
    event: str  # begin | end | appear | leave | start_moving | stop_moving
    participants: tuple[str, ...]

    @property
    def robots(self) -> tuple[int, ...]:
        return tuple(int(p.split(":")[1]) for p in self.participants if p.startswith("robot:"))


def _changes(mask: np.ndarray) -> list[tuple[int, bool]]:
    """(frame, new value) for every change of a boolean series (a True first frame counts)."""
    out = []
    if len(mask) and mask[0]:
        out.append((0, True))
    for frame in np.flatnonzero(np.diff(mask.astype(np.int8))) + 1:
        out.append((int(frame), bool(mask[frame])))
    return out


def find_keypoints(sig: Signals) -> list[DemoKeypoint]:
    """Every interaction keypoint of a demo, in frame order."""
    kps: list[DemoKeypoint] = []
    robots = [f"robot:{r}" for r in sig.robot_ids]
    objects = [f"object:{k}" for k in range(len(sig.object_index))]
    for j, rname in enumerate(robots):
        for k, oname in enumerate(objects):
            for frame, on in _changes(sig.contact[:, j, k]):
                kps.append(
                    DemoKeypoint(frame, "object_robot", "begin" if on else "end", (rname, oname))
                )
    for a in range(len(robots)):
        for b in range(a + 1, len(robots)):
            for frame, on in _changes(sig.robot_near[:, a, b]):
                kps.append(
                    DemoKeypoint(
                        frame, "robot_robot", "begin" if on else "end", (robots[a], robots[b])
                    )
                )
    for a in range(len(objects)):
        for b in range(a + 1, len(objects)):
            for frame, on in _changes(sig.object_contact[:, a, b]):
                kps.append(
                    DemoKeypoint(
                        frame, "object_object", "begin" if on else "end", (objects[a], objects[b])
                    )
                )
        for z in range(sig.in_zone.shape[2]):
            for frame, on in _changes(sig.in_zone[:, a, z]):
                kps.append(
                    DemoKeypoint(
                        frame, "object_object", "begin" if on else "end", (objects[a], f"zone:{z}")
                    )
                )
    for k, oname in enumerate(objects):
        for frame, on in _changes(sig.object_visible[:, k]):
            if frame >= lead_in_frames(sig.fps) or not on:
                kps.append(
                    DemoKeypoint(frame, "behaviour_trigger", "appear" if on else "leave", (oname,))
                )
        for frame, on in _changes(sig.object_moving[:, k]):
            kps.append(
                DemoKeypoint(
                    frame, "behaviour_trigger", "start_moving" if on else "stop_moving", (oname,)
                )
            )
    kps.sort(key=lambda kp: (kp.frame, kp.type, kp.participants))
    return kps


def appearance_frame(sig: Signals, k: int) -> int | None:
    """The frame object ``k`` appears in, if it was absent at the start (an intruder)."""
    visible = sig.object_visible[:, k]
    if visible[: lead_in_frames(sig.fps)].any() or not visible.any():
        return None
    return int(np.argmax(visible))
