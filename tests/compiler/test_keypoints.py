"""Behaviour-trigger keypoints: an appearance is a keypoint, the camera starting is not."""

from __future__ import annotations

import dataclasses

import numpy as np

from lfdc.compiler.keypoints import appearance_frame, find_keypoints
from lfdc.compiler.labelled import perfect_tracks
from lfdc.compiler.signals import compute_signals
from lfdc.compiler.tracks import lead_in_frames
from lfdc.dsl.header import CompileSettings
from lfdc.sim.demonstrators.record import run_demo
from lfdc.sim.generate import generate_scene


def test_an_appearance_is_a_keypoint_unless_in_the_lead_in() -> None:
    run = run_demo(generate_scene("intruder_attack", 3), 3)
    truth = run.recorder.finish("intruder_attack", 3, 30.0, np.eye(3), run.success)
    sig = compute_signals(perfect_tracks(truth), CompileSettings())
    (k,) = range(sig.object_visible.shape[1])
    appears = [kp for kp in find_keypoints(sig) if kp.event == "appear"]
    first = int(np.argmax(sig.object_visible[:, k]))
    assert first >= 30 and [kp.frame for kp in appears] == [first] == [appearance_frame(sig, k)]
    # The same intruder first seen in frame 3 (under a hand lifting off it): there all along.
    lead_in = lead_in_frames(sig.fps)
    assert lead_in == 15
    for seen_from, appears_at in ((3, None), (lead_in, lead_in)):
        visible = sig.object_visible.copy()
        visible[seen_from:, k] = True
        early = dataclasses.replace(sig, object_visible=visible)
        assert appearance_frame(early, k) == appears_at
        found = [kp.frame for kp in find_keypoints(early) if kp.event == "appear"]
        assert found == ([] if appears_at is None else [appears_at])
