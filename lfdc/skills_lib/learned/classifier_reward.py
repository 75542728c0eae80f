"""C(I) for the env: the goal classifier on the frame the overhead camera renders.

The classifier itself (``goal_classifier.py``, ``goal_view.py``) is another module's job;
this adapter gives each episode its camera (the scene's own, so the frame looks like a
demo's) and its goal view (the zone for a transport, the box's start pose for a rotation),
and scores every control tick's rendered frame. Nothing here reads the simulator's state
to decide whether the goal is reached: only pixels reach the classifier.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from lfdc.errors import LfdcError
from lfdc.sim.world import WorldState
from lfdc.skills_lib.learned.episode import EpisodeStart
from lfdc.skills_lib.learned.spec import ContactSpec


def _classifier_modules() -> tuple[Any, Any]:
    try:
        from lfdc.skills_lib.learned.goal_classifier import GoalClassifier
        from lfdc.skills_lib.learned.goal_view import GoalView
    except ModuleNotFoundError as exc:
        raise LfdcError(
            "the goal classifier C(I) is not part of this build yet "
            f"({exc.name} is missing): learn with --reward ik"
        ) from None
    return GoalClassifier, GoalView


class ClassifierScorer:
    """A :class:`~lfdc.skills_lib.learned.env.GoalScorer` over a trained goal classifier."""

    def __init__(self, classifier: Any, spec: ContactSpec) -> None:
        self.classifier = classifier
        self.spec = spec
        self.threshold = float(classifier.threshold)
        self._camera: Any = None
        self._view: Any = None
        self._table_to_pixel: Any = None

    def start(self, episode: EpisodeStart) -> None:
        from lfdc.sim.camera import OverheadCamera

        scene = episode.scene
        self._camera = OverheadCamera(scene.camera, scene.table, seed=episode.scene_seed)
        self._table_to_pixel = self._camera.homography_table_to_pixel
        box = next(o for o in scene.objects if o.id == episode.object_id)
        if self.spec.mode == "transport":
            centre, heading = episode.goal.goal_xy, 0.0
        else:
            centre, heading = (box.x, box.y), float(box.theta)
        self._view = self.classifier.view(
            (float(centre[0]), float(centre[1])), float(math.remainder(heading, 2 * math.pi))
        )

    def __call__(self, state: WorldState) -> float:
        if self._camera is None:
            raise RuntimeError("start() the scorer before scoring a frame")
        frame = self._camera.render(state)
        return float(self.classifier.goal_probability(frame, self._table_to_pixel, self._view))


def load_scorer(folder: Path, spec: ContactSpec) -> ClassifierScorer:
    """The scorer of the classifier saved in ``folder`` (its files' hashes checked by it)."""
    goal_classifier, _ = _classifier_modules()
    return ClassifierScorer(goal_classifier.load(folder), spec)


__all__ = ["ClassifierScorer", "load_scorer"]
