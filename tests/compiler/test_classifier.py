"""The segment classifier's sequence decoding: transitions counted, Viterbi over a timeline."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfdc.compiler import classifier as clf
from lfdc.compiler.segments import FEATURES, RobotSegment


def test_transition_table_counts_with_add_one_smoothing() -> None:
    table = clf.transition_table([["a", "b", "b"], ["a"]], ["a", "b"])
    assert table["start"] == {"a": 0.75, "b": 0.25}  # (2+1)/(2+2), (0+1)/(2+2)
    assert table["a"] == {"a": pytest.approx(1 / 3, abs=1e-6), "b": pytest.approx(2 / 3, abs=1e-6)}
    assert table["b"] == {"a": pytest.approx(1 / 3, abs=1e-6), "b": pytest.approx(2 / 3, abs=1e-6)}
    for row in table.values():
        assert math.isclose(sum(row.values()), 1.0, abs_tol=1e-5)


def test_viterbi_overrules_an_isolated_piece_the_chain_forbids() -> None:
    # Emissions say a, b, a, but b -> a almost never happens and a -> a is the rule.
    emissions = np.array([[0.9, 0.1], [0.4, 0.6], [0.9, 0.1]])
    start = np.log([0.5, 0.5])
    sticky = np.log([[0.95, 0.05], [0.05, 0.95]])
    assert clf.viterbi(emissions, start, sticky) == [0, 0, 0]
    free = np.log([[0.5, 0.5], [0.5, 0.5]])  # with no preference the tree decides
    assert clf.viterbi(emissions, start, free) == [0, 1, 0]


def test_viterbi_keeps_a_strong_change() -> None:
    emissions = np.array([[0.99, 0.01], [0.01, 0.99], [0.01, 0.99]])
    sticky = np.log([[0.9, 0.1], [0.1, 0.9]])
    assert clf.viterbi(emissions, np.log([0.5, 0.5]), sticky) == [0, 1, 1]


def _segment(robot: int, start: int, value: float) -> RobotSegment:
    features = tuple(value for _ in FEATURES)
    return RobotSegment(robot, start, start + 10, None, features)


def test_trained_model_decodes_each_robot_separately(tmp_path) -> None:
    rng = np.random.default_rng(0)
    # Feature value ~0 means "a", ~1 means "b"; timelines run a, a, b.
    x = np.concatenate(
        [rng.normal(0, 0.05, (40, len(FEATURES))), rng.normal(1, 0.05, (20, len(FEATURES)))]
    )
    y = ["a"] * 40 + ["b"] * 20
    model = clf.train(x, y, [["a", "a", "b"]] * 20, seed=0, version=9, sources=["synthetic"])
    model = clf.load(clf.save(model, tmp_path / "m"))
    # Robot 7's pieces are given out of order; robot 3's timeline is interleaved with it.
    segments = [
        _segment(7, 20, 1.0),
        _segment(3, 0, 0.0),
        _segment(7, 0, 0.0),
        _segment(3, 10, 1.0),
    ]
    assert model.predict(segments) == ["b", "a", "a", "b"]
    assert model.manifest["transitions"]["start"] == {
        "a": pytest.approx(21 / 22, abs=1e-6),
        "b": pytest.approx(1 / 22, abs=1e-6),
    }


def test_a_robot_still_through_a_long_piece_is_idle_whatever_the_tree_says() -> None:
    # A tree that tells idle from approach by the path driven alone (a poor tree).
    x = np.zeros((40, len(FEATURES)))
    x[30:, FEATURES.index("path_m")] = 1.0
    y = ["approach"] * 30 + ["idle"] * 10
    model = clf.train(x, y, [y[:3]] * 10, seed=0, version=9, sources=["synthetic"])

    def piece(start: int, seconds: float, moving: float) -> RobotSegment:
        values = dict.fromkeys(FEATURES, 0.0) | {"duration_s": seconds, "moving_frac": moving}
        return RobotSegment(0, start, start + 10, None, tuple(values[f] for f in FEATURES))

    # The tree calls all of these approach; only the one a second or more long, with the
    # robot still throughout, is idle.
    pieces = [piece(0, 2.0, 0.0), piece(10, 0.5, 0.0), piece(20, 2.0, 0.3)]
    assert model.tree.predict(np.array([p.features for p in pieces])).tolist() == ["approach"] * 3
    assert model.predict(pieces) == ["idle", "approach", "approach"]


def test_manifest_without_transitions_is_refused(tmp_path) -> None:
    x = np.zeros((4, len(FEATURES)))
    model = clf.train(x, ["a"] * 4, [["a"] * 4], seed=0, version=9, sources=[])
    model.manifest.pop("transitions")
    with pytest.raises(clf.ClassifierError, match="retrain"):
        clf.load(clf.save(model, tmp_path / "m"))


def test_cli_trains_a_classifier_from_recorded_demos(tmp_path, demo_video) -> None:
    import shutil

    from typer.testing import CliRunner

    from lfdc.cli import app
    from lfdc.sim.groundtruth import truth_path_for
    from lfdc.sim.scene import EffectsSpec

    demos = tmp_path / "demos"
    demos.mkdir()
    for name, video in (
        ("a.mp4", demo_video("intruder_attack", 1)),
        ("b.mp4", demo_video("intruder_attack", 2, None, EffectsSpec.strong(2))),
    ):
        shutil.copy(video, demos / name)
        shutil.copy(truth_path_for(video), truth_path_for(demos / name))
    out = tmp_path / "clf"
    res = CliRunner().invoke(
        app, ["classifier", "train", "--demos", str(demos), "-o", str(out), "--version", "9"]
    )
    assert res.exit_code == 0, res.output
    model = clf.load(out)
    assert model.id == "segment_skills@9" and sorted(model.manifest["sources"]) == [
        "a.mp4",
        "b.mp4",
    ]
    assert "approach" in model.labels and set(model.manifest["transitions"]) == {
        "start",
        *model.labels,
    }
    res = CliRunner().invoke(app, ["classifier", "show", str(out)])
    assert res.exit_code == 0 and "approach" in res.output

    # The demos' tracks were kept beside them, and are reused while this tracker made them.
    from dataclasses import replace

    from lfdc.compiler.labelled import tracks_for
    from lfdc.compiler.tracks import Tracks
    from lfdc.compiler.vision.pipeline import TRACKER_REVISION

    cached = demos / "a.mp4.tracks.npz"
    made = cached.stat().st_mtime_ns
    assert tracks_for(demos / "a.mp4").meta["tracker_revision"] == TRACKER_REVISION
    assert cached.stat().st_mtime_ns == made
    # Tracks an older tracker made are stale: the video is tracked again.
    old = Tracks.load(cached)
    replace(old, meta={**old.meta, "tracker_revision": TRACKER_REVISION - 1}).save(cached)
    assert tracks_for(demos / "a.mp4").meta["tracker_revision"] == TRACKER_REVISION
    assert Tracks.load(cached).meta["tracker_revision"] == TRACKER_REVISION


def test_the_quick_reader_predicts_as_scikit_learn_does() -> None:
    """On the shipped tree, inputs at its thresholds and NaNs included."""
    shipped = clf.load()
    real = clf.load(sklearn=True).tree
    nodes = real.tree_
    rng = np.random.default_rng(0)
    x = rng.normal(0.0, 3.0, (4000, len(shipped.manifest["features"])))
    inner = np.flatnonzero(nodes.feature >= 0)
    for row, node in zip(range(2000), rng.choice(inner, 2000), strict=True):
        x[row, nodes.feature[node]] = nodes.threshold[node] + rng.choice([0.0, 1e-7, -1e-7])
    x[::37, 2] = np.nan
    np.testing.assert_array_equal(shipped.tree.predict_proba(x), real.predict_proba(x))
    assert shipped.labels == [str(v) for v in real.classes_]


def test_loading_the_classifier_does_not_import_scikit_learn() -> None:
    import subprocess
    import sys

    code = "import sys; from lfdc.compiler import classifier; classifier.load(); print('sklearn' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
