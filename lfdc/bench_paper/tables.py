"""The rows of the paper's Table I and Table II, with the paper's own numbers."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TableRow:
    """One row of Table I: a task family at a robot count, with the paper's success rates.

    ``needs`` names what the method must learn or load before it can run the row:
    ``"learn"`` (a contact skill from ``lfdc learn``), ``"transport_skill"`` (the stored
    transport skill, for colour sorting), or ``None`` (behaviour tasks learn nothing).
    """

    key: str
    family: str
    robots: int | None
    label: str
    paper_method: float
    paper_baseline: float
    needs: str | None = None


TABLE_I: tuple[TableRow, ...] = (
    TableRow("intruder_attack_3", "intruder_attack", 3, "Intruder attack (3 robots)", 0.95, 0.60),
    TableRow("intruder_attack_5", "intruder_attack", 5, "Intruder attack (5 robots)", 0.92, 0.38),
    TableRow("leader_follower_3", "leader_follower", 3, "Leader follower (3 robots)", 1.00, 0.65),
    TableRow("leader_follower_4", "leader_follower", 4, "Leader follower (4 robots)", 1.00, 0.58),
    TableRow("object_transport", "object_transport", None, "Object transport", 0.80, 0.40, "learn"),
    TableRow("object_rotate", "object_rotate", None, "Object rotate", 0.67, 0.42, "learn"),
    TableRow(
        "colour_sorting", "colour_sorting", None, "Colour sorting", 0.88, 0.15, "transport_skill"
    ),
)

# Table II: the learned skill's reward (Eq. R = w1 C(I) + w2 IK - w3 fail) with both terms,
# with the keypoint term alone, and with the classifier term alone.
ABLATIONS: tuple[str, ...] = ("full", "ik_only", "classifier_only")
TABLE_II: dict[str, dict[str, float]] = {
    "object_transport": {"full": 0.80, "ik_only": 0.47, "classifier_only": 0.62},
    "object_rotate": {"full": 0.67, "ik_only": 0.24, "classifier_only": 0.48},
}

# The demonstrations are recorded with this many robots (the behaviour tasks then run with
# more, from the same task file).
DEMO_ROBOTS = 3
# Distinct evaluation seed ranges per row, so no two rows share a scene layout (as
# bench/bench_behaviour.py: row k uses seed + ROW_SEED_STRIDE * k).
ROW_SEED_STRIDE = 1000
