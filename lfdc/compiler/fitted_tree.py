"""A stored scikit-learn decision tree, read and applied without importing scikit-learn.

``lfdc compile`` asks the segment classifier for a few dozen predictions; importing
scikit-learn for them (and scipy.stats, which it pulls in) costs more than a second, more
than the rest of the compile after tracking. The pickle of a fitted
``DecisionTreeClassifier`` holds plain numpy arrays (the node table and the leaf values), so
an unpickler that builds these two small classes in place of scikit-learn's reads it, and
:meth:`FittedTree.predict_proba` walks the nodes exactly as ``sklearn.tree._tree.Tree.apply``
does (inputs as float32, ``x <= threshold`` goes left, NaN goes where the node says).
Training still uses scikit-learn (``lfdc classifier train``).
"""

from __future__ import annotations

import io
import pickle
from typing import Any

import numpy as np

_LEAF = -1  # sklearn.tree._tree.TREE_LEAF


class TreeArrays:
    """``sklearn.tree._tree.Tree`` as its pickle holds it: the node table and leaf values."""

    def __init__(self, n_features: int, n_classes: Any, n_outputs: int) -> None:
        self.n_features, self.n_outputs = int(n_features), int(n_outputs)
        self.nodes: np.ndarray = np.zeros(0)
        self.values: np.ndarray = np.zeros(0)

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.nodes = state["nodes"]
        self.values = state["values"]

    def apply(self, x: np.ndarray) -> np.ndarray:
        """The leaf each row of ``x`` (already float32) falls in."""
        left, right = self.nodes["left_child"], self.nodes["right_child"]
        feature, threshold = self.nodes["feature"], self.nodes["threshold"]
        nan_left = self.nodes["missing_go_to_left"].astype(bool)
        node = np.zeros(len(x), dtype=np.int64)
        rows = np.arange(len(x))
        inner = left[node] != _LEAF
        while inner.any():
            at, r = node[inner], rows[inner]
            value = x[r, feature[at]]
            go_left = np.where(np.isnan(value), nan_left[at], value <= threshold[at])
            node[inner] = np.where(go_left, left[at], right[at])
            inner = left[node] != _LEAF
        return node


class FittedTree:
    """A fitted ``DecisionTreeClassifier``'s state (``classes_``, ``n_classes_``, ``tree_``)."""

    classes_: np.ndarray
    n_classes_: int
    n_outputs_: int
    tree_: TreeArrays

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)

    def predict_proba(self, x: np.ndarray) -> np.ndarray:
        """Class probabilities per row, as ``DecisionTreeClassifier.predict_proba`` gives them."""
        if self.n_outputs_ != 1:
            raise ValueError("only single-output trees are read without scikit-learn")
        leaves = self.tree_.apply(np.asarray(x, dtype=np.float32))
        return self.tree_.values[leaves][:, 0, : self.n_classes_]


_STAND_INS = {
    ("sklearn.tree._classes", "DecisionTreeClassifier"): FittedTree,
    ("sklearn.tree._tree", "Tree"): TreeArrays,
}


class _Unpickler(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        stand_in = _STAND_INS.get((module, name))
        if stand_in is not None:
            return stand_in
        if module.startswith("sklearn"):
            raise pickle.UnpicklingError(f"not a plain decision tree: it holds {module}.{name}")
        return super().find_class(module, name)


def load_fitted_tree(blob: bytes) -> FittedTree:
    """Read the pickle of a fitted single-output ``DecisionTreeClassifier``."""
    tree = _Unpickler(io.BytesIO(blob)).load()
    if not isinstance(tree, FittedTree):
        raise pickle.UnpicklingError(f"not a decision tree classifier: {type(tree).__name__}")
    return tree
