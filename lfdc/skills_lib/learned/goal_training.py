"""Training the goal classifier: demos in, a thresholded CNN with its held-out metrics out.

Demos are split by demo (never by frame: neighbouring frames are near copies), the network
is trained with a seed and deterministic ops on one or two cores, and the threshold is the
lowest at or above one half whose false-positive rate on the validation demos stays within
``max_false_positive_rate``: a reward classifier's false positives are what a policy learns
to exploit (SERL), so they are bought down with a few missed goal frames.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lfdc.dsl.graph import TaskGraph
from lfdc.errors import LfdcError
from lfdc.skills_lib.learned.goal_classifier import GoalClassifier, build_network, to_tensor
from lfdc.skills_lib.learned.goal_data import (
    SOURCE_REAL,
    GoalDataset,
    SampleCounts,
    build_dataset,
    view_half_extent_m,
)
from lfdc.skills_lib.learned.goal_demo import (
    GoalDataError,
    GoalDemo,
    check_demo_goal,
    compile_goal_demo,
    demo_videos,
    learned_segment,
)

Progress = Callable[[str], None]
LOSS_WINDOW = 100  # steps per recorded training-loss point
MIN_DEMOS = 2  # one to train on, one to choose the threshold on


@dataclass(frozen=True)
class TrainSettings:
    """Everything that shapes a trained classifier (recorded in its metrics)."""

    size_px: int = 64
    steps: int = 800  # gradient steps (a few demos still get enough of them)
    batch_size: int = 64
    learning_rate: float = 1e-3
    validation_fraction: float = 0.2  # of the demos, at least one
    max_false_positive_rate: float = 0.01  # on the validation demos, at the threshold
    torch_threads: int = 1  # two threads ran each step ~5x slower on two shared cores
    shift_px: int = 2  # augmentation: random shifts up to this many pixels
    brightness: float = 0.15  # augmentation: gain and offset up to this fraction
    noise_sigma: float = 4.0  # augmentation: Gaussian pixel noise up to this sigma
    counts: SampleCounts = field(default_factory=SampleCounts)


@contextlib.contextmanager
def torch_threads(n: int) -> Iterator[None]:
    """Run with ``n`` intra-op threads and deterministic ops, then restore the caller's."""
    import torch

    old_threads = torch.get_num_threads()
    old_det = torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(n)
    torch.use_deterministic_algorithms(True)
    try:
        yield
    finally:
        torch.set_num_threads(old_threads)
        torch.use_deterministic_algorithms(old_det)


def split_by_demo(n_demos: int, fraction: float, seed: int) -> np.ndarray:
    """Indices of the validation demos (a seeded choice of ``fraction`` of them, at least 1)."""
    if n_demos < MIN_DEMOS:
        raise GoalDataError(f"need at least 2 usable demos to train and validate, got {n_demos}")
    k = min(n_demos - 1, max(1, round(fraction * n_demos)))
    return np.sort(np.random.default_rng([seed, 17]).choice(n_demos, k, replace=False))


def augment(crops: np.ndarray, rng: np.random.Generator, s: TrainSettings) -> np.ndarray:
    """Shifted, recoloured, brightened and noised copies (what varies, not the goal)."""
    n, h, w, _ = crops.shape
    p = s.shift_px
    padded = np.pad(crops, ((0, 0), (p, p), (p, p), (0, 0)), mode="edge")
    dx, dy = rng.integers(0, 2 * p + 1, (2, n))
    # a random channel order per crop: a demo's box and zone colours are one draw of the
    # palette, and the goal is where the box lies, not which colour it is (grey stays grey)
    perms = rng.permuted(np.tile(np.arange(3), (n, 1)), axis=1)
    out = np.stack(
        [padded[i, dy[i] : dy[i] + h, dx[i] : dx[i] + w][:, :, perms[i]] for i in range(n)]
    )
    gain = rng.uniform(1 - s.brightness, 1 + s.brightness, (n, 1, 1, 1))
    offset = rng.uniform(-s.brightness, s.brightness, (n, 1, 1, 1)) * 255 * 0.5
    sigma = rng.uniform(0, s.noise_sigma, (n, 1, 1, 1))
    noisy = out * gain + offset + rng.standard_normal(out.shape, dtype=np.float32) * sigma
    return np.clip(noisy, 0, 255).astype(np.uint8)


def fit(network: Any, train: GoalDataset, s: TrainSettings, seed: int) -> list[float]:
    """Adam on class-balanced binary cross-entropy for ``s.steps`` steps over reshuffled
    passes; returns the mean loss of each hundred steps."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng([seed, 23])
    opt = torch.optim.Adam(network.parameters(), lr=s.learning_rate)
    pos = max(1, int(train.labels.sum()))
    neg = max(1, len(train) - pos)
    loss_fn = torch.nn.BCEWithLogitsLoss(pos_weight=torch.tensor(neg / pos))
    losses: list[float] = []
    window: list[float] = []
    network.train()
    order = rng.permutation(len(train))
    at = 0
    for _ in range(s.steps):
        if at + s.batch_size > len(order):
            order, at = rng.permutation(len(train)), 0
        idx = order[at : at + s.batch_size]
        at += s.batch_size
        x = to_tensor(augment(train.crops[idx], rng, s))
        y = torch.from_numpy(train.labels[idx].astype(np.float32))
        opt.zero_grad()
        loss = loss_fn(network(x)[:, 0], y)
        loss.backward()
        opt.step()
        window.append(loss.item())
        if len(window) == LOSS_WINDOW:
            losses.append(float(np.mean(window)))
            window = []
    network.eval()
    return losses


def choose_threshold(probs: np.ndarray, labels: np.ndarray, max_fp_rate: float) -> float:
    """The lowest threshold >= 0.5 with at most ``max_fp_rate`` of the negatives above it."""
    neg = np.sort(probs[labels == 0])[::-1]
    allowed = int(np.floor(max_fp_rate * len(neg)))
    if len(neg) == 0 or allowed >= len(neg):
        return 0.5
    # strictly above the (allowed+1)-th highest negative score
    return float(max(0.5, np.nextafter(neg[allowed], np.float32(1.0))))


def confusion(probs: np.ndarray, labels: np.ndarray, threshold: float) -> dict[str, Any]:
    """Accuracy, false-positive and false-negative rates, and the confusion matrix."""
    pred = probs >= threshold
    tp = int(np.sum(pred & (labels == 1)))
    fp = int(np.sum(pred & (labels == 0)))
    tn = int(np.sum(~pred & (labels == 0)))
    fn = int(np.sum(~pred & (labels == 1)))
    n = max(1, tp + fp + tn + fn)
    return {
        "examples": tp + fp + tn + fn,
        "accuracy": (tp + tn) / n,
        "false_positive_rate": fp / max(1, fp + tn),
        "false_negative_rate": fn / max(1, fn + tp),
        # rows: true label (0, 1); columns: predicted label (0, 1)
        "confusion_matrix": [[tn, fp], [fn, tp]],
    }


def evaluate(clf: GoalClassifier, data: GoalDataset) -> dict[str, Any]:
    """Metrics at the classifier's threshold: all, real frames, rendered, and per kind."""
    probs = clf.probability(data.crops)
    out = {"all": confusion(probs, data.labels, clf.threshold)}
    real = data.source == SOURCE_REAL
    out["real"] = confusion(probs[real], data.labels[real], clf.threshold)
    out["rendered"] = confusion(probs[~real], data.labels[~real], clf.threshold)
    kinds = np.array(data.kinds)
    out["accuracy_by_kind"] = {
        str(k): float(np.mean((probs[kinds == k] >= clf.threshold) == data.labels[kinds == k]))
        for k in sorted(set(data.kinds))
    }
    return out


def train_from_demos(
    demos: list[GoalDemo],
    *,
    task_name: str,
    segment_id: str,
    seed: int,
    settings: TrainSettings | None = None,
    progress: Progress | None = None,
) -> GoalClassifier:
    """Dataset, split, fit, threshold and metrics from already compiled demos."""
    s = settings or TrainSettings()
    say = progress or (lambda _msg: None)
    t0 = time.perf_counter()
    half = view_half_extent_m(demos)
    data = build_dataset(demos, half, s.size_px, seed, s.counts)
    val_ids = split_by_demo(len(demos), s.validation_fraction, seed)
    is_val = np.isin(data.demo_index, val_ids)
    train, val = data.subset(~is_val), data.subset(is_val)
    t_data = time.perf_counter() - t0
    say(f"dataset: {len(train)} training and {len(val)} validation crops ({t_data:.1f} s)")
    import torch

    with torch_threads(s.torch_threads):
        torch.manual_seed(seed)
        net = build_network(s.size_px)
        losses = fit(net, train, s, seed)
        reference = "zone" if demos[0].zone_track is not None else "object_start"
        clf = GoalClassifier(net, half, s.size_px, 0.5, reference, task_name, segment_id)  # type: ignore[arg-type]
        clf.threshold = choose_threshold(
            clf.probability(val.crops), val.labels, s.max_false_positive_rate
        )
        metrics = {"validation": evaluate(clf, val), "training": evaluate(clf, train)}
    t_fit = time.perf_counter() - t0 - t_data
    say(f"trained {s.steps} steps in {t_fit:.1f} s; threshold {clf.threshold:.3f}")
    settings_record = asdict(s)
    clf.metrics = {
        **metrics,
        "seed": seed,
        "demos": [str(d.video.name) for d in demos],
        "validation_demos": [str(demos[i].video.name) for i in val_ids],
        "loss_per_100_steps": [round(v, 5) for v in losses],
        "settings": settings_record,
        "dataset_s": round(t_data, 2),
        "fit_s": round(t_fit, 2),
    }
    return clf


def load_goal_demos(
    videos: list[Path],
    task: TaskGraph,
    segment_id: str | None,
    progress: Progress | None = None,
    compile_cache: Path | None = None,
) -> tuple[list[GoalDemo], dict[str, str]]:
    """Compile each video (pixels only); the usable demos, and why each other one is not."""
    seg = learned_segment(task, segment_id)
    say = progress or (lambda _msg: None)
    demos, skipped = [], {}
    for k, video in enumerate(videos):
        try:
            demo = compile_goal_demo(video, seg, compile_cache)
        except LfdcError as exc:
            skipped[video.name] = str(exc).splitlines()[0]
            continue
        reason = check_demo_goal(demo)
        if reason is not None:
            skipped[video.name] = reason
            continue
        demos.append(demo)
        say(f"compiled {k + 1}/{len(videos)} demos ({len(demos)} usable)")
    return demos, skipped


def train_goal_classifier(
    demos_dir: Path,
    task: TaskGraph,
    segment_id: str | None = None,
    *,
    seed: int,
    settings: TrainSettings | None = None,
    progress: Progress | None = None,
    compile_cache: Path | None = None,
) -> GoalClassifier:
    """C(I) for ``segment_id`` of ``task`` (default: the first learned), from demo videos."""
    seg = learned_segment(task, segment_id)
    videos = demo_videos(Path(demos_dir))
    demos, skipped = load_goal_demos(videos, task, seg.id, progress, compile_cache)
    if len(demos) < MIN_DEMOS:
        why = "; ".join(f"{name}: {reason}" for name, reason in list(skipped.items())[:3])
        raise GoalDataError(
            f"{demos_dir}: {len(demos)} of {len(demos) + len(skipped)} demos show segment "
            f"'{seg.id}' reaching its goal, {MIN_DEMOS} needed ({why})"
        )
    clf = train_from_demos(
        demos,
        task_name=task.task,
        segment_id=seg.id,
        seed=seed,
        settings=settings,
        progress=progress,
    )
    clf.metrics["demos_skipped"] = skipped
    return clf
