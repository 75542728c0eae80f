"""The segment classifier: a scikit-learn decision tree from segment features to skill labels.

The tree judges each piece of a robot's timeline on its own; skills, though, come in an
order (approach, move to contact, push, detach, retreat), so a robot's pieces are decoded
together: the tree's class probabilities are the emissions of a hidden Markov chain whose
transition probabilities are counted from the training timelines, and the Viterbi path
is the labelling. An isolated piece the tree calls ``rotate`` in the middle of an approach
costs more than it explains and is relabelled.

It is trained from labelled segments of recorded demos (``lfdc classifier train``),
reproducibly from a seed, and stored versioned in the skill library the way SB3 stores a
policy: a folder with a JSON manifest (id, features, labels, library versions, the model's
sha256) beside the pickled tree. Loading checks the hash and the feature list before use,
and reads the tree without scikit-learn (:mod:`~lfdc.compiler.fitted_tree`).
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
from lfdc.compiler.fitted_tree import FittedTree, load_fitted_tree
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
    stored: bytes | None = None  # the pickle it was loaded from, saved again as it was

    @property
    def id(self) -> str:
        return f"{self.manifest['name']}@{self.manifest['version']}"

    @property
    def labels(self) -> list[str]:
        return [str(v) for v in self.tree.classes_]

    def predict(self, segments: list[RobotSegment]) -> list[str]:
        """A label per segment: each robot's segments (in time order) decoded together."""
        out = [""] * len(segments)
        by_robot: dict[int, list[int]] = {}
        for i, s in enumerate(segments):
            by_robot.setdefault(s.robot, []).append(i)
        log_start, log_step = self._log_transitions()
        for rows in by_robot.values():
            rows.sort(key=lambda i: segments[i].start)
            x = np.array([segments[i].features for i in rows], dtype=np.float64)
            path = viterbi(self._emissions(x), log_start, log_step)
            for i, k in zip(rows, path, strict=True):
                out[i] = self.labels[k]
        return out

    def _emissions(self, x: np.ndarray) -> np.ndarray:
        """The tree's class probabilities, except where the label is known by definition:
        a robot standing still through a whole piece of a second or more, by nothing that
        gives, is idle (what a viewer sees, as the ground truth has it), whichever leaf
        of the tree the piece falls in."""
        probs = self.tree.predict_proba(x)
        if "idle" in self.labels:
            f = {name: x[:, k] for k, name in enumerate(self.manifest["features"])}
            still = (
                (f["moving_frac"] == 0.0)
                & (f["object_moving_frac"] == 0.0)
                & (f["duration_s"] >= STILL_PIECE_S)
            )
            probs[still] = 0.0
            probs[still, self.labels.index("idle")] = 1.0
        return probs

    def _log_transitions(self) -> tuple[np.ndarray, np.ndarray]:
        table = self.manifest["transitions"]
        labels = self.labels
        start = np.log([table["start"][b] for b in labels])
        step = np.log([[table[a][b] for b in labels] for a in labels])
        return start, step


# Floor under the tree's leaf probabilities: a pure leaf is evidence, not certainty.
EMISSION_FLOOR = 1e-3
# A piece this long (s) with its robot still throughout is idle, whatever the tree says.
STILL_PIECE_S = 1.0


def viterbi(emissions: np.ndarray, log_start: np.ndarray, log_step: np.ndarray) -> list[int]:
    """Most probable state sequence of a chain with these (N, K) emission probabilities."""
    log_e = np.log(np.clip(emissions, EMISSION_FLOOR, 1.0))
    score = log_start + log_e[0]
    back = []
    for row in log_e[1:]:
        cand = score[:, None] + log_step
        back.append(np.argmax(cand, axis=0))
        score = cand.max(axis=0) + row
    path = [int(np.argmax(score))]
    for b in reversed(back):
        path.append(int(b[path[-1]]))
    return path[::-1]


def transition_table(sequences: list[list[str]], labels: list[str]) -> dict[str, dict[str, float]]:
    """P(next label | label) and P(first label), counted with add-one smoothing."""
    index = {name: k for k, name in enumerate(labels)}
    counts = np.ones((len(labels) + 1, len(labels)))  # row 0: the start of a timeline
    for seq in sequences:
        prev = 0
        for name in seq:
            counts[prev, index[name]] += 1
            prev = index[name] + 1
    probs = counts / counts.sum(axis=1, keepdims=True)
    return {
        src: {dst: round(float(p), 6) for dst, p in zip(labels, row, strict=True)}
        for src, row in zip(["start", *labels], probs, strict=True)
    }


def train(
    x: np.ndarray,
    y: list[str],
    sequences: list[list[str]],
    *,
    seed: int,
    version: int,
    sources: list[str],
    max_depth: int = 12,
    min_samples_leaf: int = 10,
) -> SegmentClassifier:
    """Fit the tree on features ``x`` (rows in :data:`FEATURES` order) and labels ``y``, and
    the label chain on ``sequences`` (each robot's labels in time order)."""
    from sklearn import __version__ as sklearn_version
    from sklearn.tree import DecisionTreeClassifier

    if len(y) == 0:
        raise ClassifierError("no labelled segments to train on")
    tree = DecisionTreeClassifier(
        max_depth=max_depth,
        min_samples_leaf=min_samples_leaf,
        # Unweighted: labels are judged segment by segment, most of which are idle or
        # approach; balancing the classes made ambiguous idle pieces detach or transport
        # (1.5 points of segment accuracy on the development demos).
        class_weight=None,
        random_state=seed,
    )
    tree.fit(x, np.asarray(y))
    labels, counts = np.unique(np.asarray(y), return_counts=True)
    manifest = {
        "name": CLASSIFIER_NAME,
        "version": version,
        "kind": "sklearn.tree.DecisionTreeClassifier + Viterbi over skill transitions",
        "features": list(FEATURES),
        "labels": [str(v) for v in tree.classes_],
        "transitions": transition_table(sequences, [str(v) for v in tree.classes_]),
        "training_counts": {str(k): int(v) for k, v in zip(labels, counts, strict=True)},
        "training_accuracy": float(tree.score(x, np.asarray(y))),
        "seed": seed,
        "max_depth": max_depth,
        "min_samples_leaf": min_samples_leaf,
        "class_weight": None,
        "sources": sources,
        "lfdc_version": lfdc.__version__,
        "sklearn_version": sklearn_version,
    }
    return SegmentClassifier(tree, manifest)


def save(classifier: SegmentClassifier, folder: str | os.PathLike[str]) -> Path:
    """Write ``folder/tree.pkl`` and ``folder/manifest.json`` (atomically, model first)."""
    out = Path(folder)
    blob = classifier.stored
    if blob is None:
        if isinstance(classifier.tree, FittedTree):
            raise ClassifierError("a tree read by the quick reader is saved from its pickle")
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


def load(
    folder: str | os.PathLike[str] | None = None, *, sklearn: bool = False
) -> SegmentClassifier:
    """Load a stored classifier, checking its hash and feature list first; ``sklearn``:
    as scikit-learn's own estimator (to print or refit it), not the quick reader."""
    path = Path(folder) if folder is not None else store_path()
    try:
        manifest = json.loads((path / MANIFEST_FILE).read_text())
        blob = (path / MODEL_FILE).read_bytes()
    except (OSError, ValueError) as exc:
        raise ClassifierError(f"{path}: cannot read classifier: {exc}") from None
    if not isinstance(manifest, dict):
        raise ClassifierError(f"{path / MANIFEST_FILE}: not a JSON object")
    if hashlib.sha256(blob).hexdigest() != manifest.get("sha256"):
        raise ClassifierError(f"{path}: {MODEL_FILE} does not match the hash in its manifest")
    if manifest.get("features") != list(FEATURES) or "transitions" not in manifest:
        raise ClassifierError(
            f"{path}: trained on other features than this lfdc computes; retrain it"
        )
    try:  # read without importing scikit-learn: see lfdc.compiler.fitted_tree
        tree = pickle.loads(blob) if sklearn else load_fitted_tree(blob)
    except (pickle.UnpicklingError, AttributeError, KeyError, ValueError) as exc:
        raise ClassifierError(
            f"{path}: {MODEL_FILE} is not a stored decision tree: {exc}"
        ) from None
    model = SegmentClassifier(tree, manifest, blob)
    if set(manifest["transitions"]) != {"start", *model.labels}:
        raise ClassifierError(f"{path}: its transition table does not match its labels")
    return model
