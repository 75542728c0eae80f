"""The segment classifier: a scikit-learn decision tree from segment features to skill labels.

It is trained from labelled segments of recorded demos (``lfdc classifier train``),
reproducibly from a seed, and stored versioned in the skill library the way SB3 stores a
policy: a folder with a JSON manifest (id, features, labels, library versions, the model's
sha256) beside the pickled tree. Loading checks the hash and the feature list before use.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import lfdc
from lfdc.compiler.segments import FEATURES, RobotSegment
from lfdc.errors import LfdcError
from lfdc.files import atomic_write_bytes, atomic_write_text

CLASSIFIER_NAME = "segment_skills"
STORE = Path(__file__).resolve().parents[1] / "skills_lib" / "classifiers"
MODEL_FILE = "tree.pkl"
MANIFEST_FILE = "manifest.json"


class ClassifierError(LfdcError):
    """A stored classifier is missing, damaged, or was built for other features."""


@dataclass
class SegmentClassifier:
    """A fitted decision tree with the manifest that describes it."""

    tree: Any
    manifest: dict[str, Any]

    @property
    def id(self) -> str:
        return f"{self.manifest['name']}@{self.manifest['version']}"

    def predict(self, segments: list[RobotSegment]) -> list[str]:
        if not segments:
            return []
        x = np.array([s.features for s in segments], dtype=np.float64)
        return [str(label) for label in self.tree.predict(x)]


def train(
    x: np.ndarray, y: list[str], *, seed: int, version: int, sources: list[str], max_depth: int = 8
) -> SegmentClassifier:
    """Fit the tree on features ``x`` (rows in :data:`FEATURES` order) and labels ``y``."""
    from sklearn import __version__ as sklearn_version
    from sklearn.tree import DecisionTreeClassifier

    if len(y) == 0:
        raise ClassifierError("no labelled segments to train on")
    tree = DecisionTreeClassifier(
        max_depth=max_depth, min_samples_leaf=2, class_weight="balanced", random_state=seed
    )
    tree.fit(x, np.asarray(y))
    labels, counts = np.unique(np.asarray(y), return_counts=True)
    manifest = {
        "name": CLASSIFIER_NAME,
        "version": version,
        "kind": "sklearn.tree.DecisionTreeClassifier",
        "features": list(FEATURES),
        "labels": [str(v) for v in tree.classes_],
        "training_counts": {str(k): int(v) for k, v in zip(labels, counts, strict=True)},
        "training_accuracy": float(tree.score(x, np.asarray(y))),
        "seed": seed,
        "max_depth": max_depth,
        "sources": sources,
        "lfdc_version": lfdc.__version__,
        "sklearn_version": sklearn_version,
    }
    return SegmentClassifier(tree, manifest)


def save(classifier: SegmentClassifier, folder: str | os.PathLike[str]) -> Path:
    """Write ``folder/tree.pkl`` and ``folder/manifest.json`` (atomically, model first)."""
    out = Path(folder)
    blob = pickle.dumps(classifier.tree, protocol=5)
    manifest = dict(classifier.manifest, sha256=hashlib.sha256(blob).hexdigest())
    atomic_write_bytes(out / MODEL_FILE, blob)
    atomic_write_text(out / MANIFEST_FILE, json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return out


def store_path(version: int | None = None, store: Path = STORE) -> Path:
    """The folder of ``segment_skills@version`` (the highest when ``None``)."""
    if version is not None:
        return store / f"{CLASSIFIER_NAME}@{version}"
    found = sorted(
        (int(p.name.split("@")[1]), p)
        for p in store.glob(f"{CLASSIFIER_NAME}@*")
        if p.name.split("@")[1].isdigit()
    )
    if not found:
        raise ClassifierError(
            f"no segment classifier in {store}; train one with `lfdc classifier train`"
        )
    return found[-1][1]


def load(folder: str | os.PathLike[str] | None = None) -> SegmentClassifier:
    """Load a stored classifier, checking its hash and feature list first."""
    path = Path(folder) if folder is not None else store_path()
    try:
        manifest = json.loads((path / MANIFEST_FILE).read_text())
        blob = (path / MODEL_FILE).read_bytes()
    except (OSError, ValueError) as exc:
        raise ClassifierError(f"{path}: cannot read classifier: {exc}") from None
    if hashlib.sha256(blob).hexdigest() != manifest.get("sha256"):
        raise ClassifierError(f"{path}: {MODEL_FILE} does not match the hash in its manifest")
    if manifest.get("features") != list(FEATURES):
        raise ClassifierError(
            f"{path}: trained on other features than this lfdc computes; retrain it"
        )
    return SegmentClassifier(pickle.loads(blob), manifest)
