"""Ground truth turned into the tracks a flawless vision stage would give (for scoring)."""

from __future__ import annotations

import numpy as np

from lfdc.compiler.keypoints import find_keypoints
from lfdc.compiler.labelled import perfect_tracks
from lfdc.compiler.signals import compute_signals
from lfdc.dsl.header import CompileSettings
from lfdc.sim.demonstrators.record import run_demo
from lfdc.sim.generate import generate_scene


def test_perfect_tracks_see_the_simulators_contacts() -> None:
    run = run_demo(generate_scene("object_transport", 1), 1)
    truth = run.recorder.finish("object_transport", 1, 30.0, np.eye(3), run.success)
    tracks = perfect_tracks(truth)
    assert [r.robot_id for r in tracks.robots] == [r.id for r in truth.robots]
    assert [z.kind for z in tracks.zones] == ["zone"] and tracks.frame_count == truth.frame_count
    sig = compute_signals(tracks, CompileSettings())
    (box,) = truth.objects
    for j, robot in enumerate(truth.robots):
        physics = np.zeros(truth.frame_count, dtype=bool)
        for ev in sorted(truth.contacts, key=lambda e: e.frame):
            if {ev.a, ev.b} == {f"robot:{robot.id}", box.id}:
                physics[ev.frame :] = ev.event == "begin"
        seen = sig.contact[:, j, 0]
        if physics.any():  # the pushers: in contact wherever the engine has them touching,
            assert seen[physics].mean() > 0.95
            # and beyond that only where the engine bounced inside the hysteresis band.
            bounce = seen & ~physics
            assert np.median(sig.gap[bounce, j, 0]) < CompileSettings().contact_release_m
        else:
            assert not seen.any()
    kinds = {kp.type for kp in find_keypoints(sig)}
    assert {"object_robot", "object_object", "behaviour_trigger"} <= kinds  # box enters the zone
