"""The binary goal classifier C(I) of the paper (Sec. IV-C): is the goal reached in this frame?

A small CNN on a goal-centred crop of the overhead frame (:class:`GoalView`), a threshold
chosen on held-out demos for a low false-positive rate, and the metrics it was chosen with.
Saved as SB3 saves a policy: the weights (``classifier.pt``) beside a JSON manifest
(``classifier.json``: view, threshold, metrics, library versions, the weights' sha256 and
its own), both checked on load. torch is imported here only, never by ``lfdc.skills_lib``.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

import lfdc
from lfdc.errors import LfdcError
from lfdc.files import atomic_write_bytes, atomic_write_text
from lfdc.skills_lib.learned.goal_view import GoalView

if TYPE_CHECKING:
    import torch

WEIGHTS_FILE = "classifier.pt"
MANIFEST_FILE = "classifier.json"
FORMAT = "lfdc.goal_classifier"
FORMAT_VERSION = 1
# Channels of the four conv stages (each halves the crop): enough for a box's edges and its
# dot, small enough that the SAC reward can score a frame every few control steps.
CHANNELS = (8, 16, 32, 32)
HIDDEN = 64
# Inference batch size at most: bounds memory when a caller scores a whole video at once.
INFER_BATCH = 256
# Intra-op threads while scoring: on two shared cores a second thread made one 64 px frame
# ~30x slower (the threads spin against each other and the other processes).
INFER_THREADS = 1
ViewReference = Literal["zone", "object_start"]


class GoalClassifierError(LfdcError):
    """A stored goal classifier is missing, damaged or edited."""


def build_network(size_px: int) -> torch.nn.Module:
    """Conv(3x3)+BatchNorm+ReLU+MaxPool stages, then a 64-unit layer and one logit."""
    import torch.nn as nn

    layers: list[nn.Module] = []
    c_in = 3
    for c in CHANNELS:
        layers += [nn.Conv2d(c_in, c, 3, padding=1), nn.BatchNorm2d(c), nn.ReLU(), nn.MaxPool2d(2)]
        c_in = c
    side = size_px // 2 ** len(CHANNELS)
    layers += [nn.Flatten(), nn.Linear(c_in * side * side, HIDDEN), nn.ReLU(), nn.Linear(HIDDEN, 1)]
    return nn.Sequential(*layers)


def to_tensor(crops: np.ndarray) -> torch.Tensor:
    """(B, H, W, 3) uint8 BGR -> (B, 3, H, W) float32 in [0, 1]."""
    import torch

    return torch.from_numpy(np.ascontiguousarray(crops)).permute(0, 3, 1, 2).float().div_(255.0)


@dataclass
class GoalClassifier:
    """C(I): a network, its view, its threshold, and what it scored on held-out demos."""

    network: torch.nn.Module
    half_extent_m: float
    size_px: int
    threshold: float
    reference: ViewReference
    task: str = ""
    segment_id: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)

    def view(self, centre_xy: tuple[float, float], heading_rad: float = 0.0) -> GoalView:
        """This classifier's view at a goal: the zone's centre (heading 0) for transport,
        the object's start pose for rotate."""
        return GoalView(
            (float(centre_xy[0]), float(centre_xy[1])),
            float(heading_rad),
            self.half_extent_m,
            self.size_px,
        )

    def probability(self, crops: np.ndarray) -> np.ndarray:
        """P(goal reached) for each (B, H, W, 3) uint8 crop."""
        import torch

        crops = np.asarray(crops, dtype=np.uint8)
        if crops.ndim != 4 or crops.shape[1:] != (self.size_px, self.size_px, 3):
            raise ValueError(
                f"crops must be (B, {self.size_px}, {self.size_px}, 3) uint8, got {crops.shape}"
            )
        self.network.eval()
        out = []
        threads = torch.get_num_threads()
        torch.set_num_threads(INFER_THREADS)
        try:
            with torch.inference_mode():
                for i in range(0, len(crops), INFER_BATCH):
                    logits = self.network(to_tensor(crops[i : i + INFER_BATCH]))
                    out.append(torch.sigmoid(logits[:, 0]).numpy())
        finally:
            torch.set_num_threads(threads)
        return np.concatenate(out) if out else np.zeros(0, np.float32)

    def goal_probability(
        self, frame_bgr: np.ndarray, table_to_pixel: np.ndarray, view: GoalView
    ) -> float:
        """P(goal reached) in one camera frame, seen through ``view``."""
        return float(self.probability(view.crop(frame_bgr, table_to_pixel)[None])[0])

    def reached(self, frame_bgr: np.ndarray, table_to_pixel: np.ndarray, view: GoalView) -> bool:
        """Whether the frame shows the goal reached (probability at or above the threshold)."""
        return self.goal_probability(frame_bgr, table_to_pixel, view) >= self.threshold

    # --- files -------------------------------------------------------------------------

    def save(self, folder: Path) -> dict[str, str]:
        """Write ``classifier.pt`` and ``classifier.json`` into ``folder`` (atomically);
        returns {file name: sha256} for a skill manifest."""
        import torch

        buf = io.BytesIO()
        torch.save(self.network.state_dict(), buf)
        blob = buf.getvalue()
        weights_sha = hashlib.sha256(blob).hexdigest()
        manifest = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "task": self.task,
            "segment_id": self.segment_id,
            "reference": self.reference,
            "view": {"half_extent_m": self.half_extent_m, "size_px": self.size_px},
            "network": {"channels": list(CHANNELS), "hidden": HIDDEN},
            "threshold": self.threshold,
            "metrics": self.metrics,
            "libraries": library_versions(),
            "weights_sha256": weights_sha,
        }
        manifest["content_sha256"] = _content_sha(manifest)
        text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
        atomic_write_bytes(folder / WEIGHTS_FILE, blob)
        atomic_write_text(folder / MANIFEST_FILE, text)
        return {
            WEIGHTS_FILE: weights_sha,
            MANIFEST_FILE: hashlib.sha256(text.encode()).hexdigest(),
        }

    @classmethod
    def load(cls, folder: Path) -> GoalClassifier:
        """Read a classifier written by :meth:`save`; refuses a truncated or edited file."""
        import torch

        manifest = _read_manifest(folder / MANIFEST_FILE)
        weights = folder / WEIGHTS_FILE
        try:
            blob = weights.read_bytes()
        except OSError as exc:
            raise GoalClassifierError(
                f"{weights}: cannot read the classifier weights: {exc}"
            ) from None
        if hashlib.sha256(blob).hexdigest() != manifest["weights_sha256"]:
            raise GoalClassifierError(
                f"{weights}: sha256 differs from the one in {MANIFEST_FILE} "
                "(truncated or edited); retrain or restore it"
            )
        view = manifest["view"]
        net = build_network(int(view["size_px"]))
        try:
            state = torch.load(io.BytesIO(blob), weights_only=True)
            net.load_state_dict(state)
        except Exception as exc:
            raise GoalClassifierError(f"{weights}: not this classifier's weights: {exc}") from None
        net.eval()
        return cls(
            network=net,
            half_extent_m=float(view["half_extent_m"]),
            size_px=int(view["size_px"]),
            threshold=float(manifest["threshold"]),
            reference=manifest["reference"],
            task=str(manifest.get("task", "")),
            segment_id=str(manifest.get("segment_id", "")),
            metrics=dict(manifest.get("metrics", {})),
        )


def _content_sha(manifest: dict[str, Any]) -> str:
    """sha256 of the manifest's content without its own hash (canonical JSON)."""
    body = {k: v for k, v in manifest.items() if k != "content_sha256"}
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def _read_manifest(path: Path) -> dict[str, Any]:
    """The manifest, checked: parseable, this format, not edited since it was written."""
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise GoalClassifierError(f"{path}: cannot read the classifier manifest: {exc}") from None
    except json.JSONDecodeError as exc:
        raise GoalClassifierError(f"{path}: not valid JSON (truncated?): {exc}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise GoalClassifierError(f"{path}: not a goal classifier manifest (format {FORMAT!r})")
    if int(manifest.get("version", 0)) > FORMAT_VERSION:
        raise GoalClassifierError(
            f"{path}: version {manifest['version']} is newer than this lfdc reads ({FORMAT_VERSION})"
        )
    if manifest.get("content_sha256") != _content_sha(manifest):
        raise GoalClassifierError(
            f"{path}: edited since it was written (its content_sha256 differs)"
        )
    threshold = manifest.get("threshold")
    if not isinstance(threshold, float | int) or not math.isfinite(threshold):
        raise GoalClassifierError(f"{path}: 'threshold' must be a number")
    return manifest


def library_versions() -> dict[str, str]:
    """The versions that shaped the weights and the crops."""
    import cv2
    import torch

    return {
        "lfdc": lfdc.__version__,
        "torch": torch.__version__,
        "numpy": np.__version__,
        "opencv": cv2.__version__,
    }
