"""Regenerate the corpus of bad task files from one good base (run by hand, then review).

Each bad file ends with ``# expect: LINE:COL: FIELD: MESSAGE`` lines: exactly the problems
``lfdc validate`` must report, in order. The expectations are written by hand below, not
captured from the validator.
"""

from pathlib import Path

HERE = Path(__file__).parent / "bad"

BASE = """\
format_version: 1
task: mini
entities:
  roles:
    - id: pusher
      robots: {min: 1, max: 2}
    - id: helper
  objects:
    - id: box
      shape: box
  zones:
    - id: goal
keypoints:
  - {id: k0, frame: 0, time_s: 0.0, type: boundary, event: start}
  - {id: k1, frame: 30, time_s: 1.0, type: object_robot, participants: [pusher, box]}
  - {id: k2, frame: 90, time_s: 3.0, type: object_object, participants: [box, goal]}
segments:
  - id: s_approach
    roles: [pusher]
    label: approach
    skill: approach@1
    start: k0
    end: k1
    goal: {type: contact, object: box, toward: goal}
  - id: s_contact
    roles: [pusher]
    label: move_to_contact
    skill: move_to_contact@1
    start: k0
    end: k1
    goal: {type: contact, object: box}
  - id: s_retreat
    roles: [pusher]
    label: retreat
    skill: retreat@1
    start: k1
    end: k2
    goal: {type: clearance, reference: box, distance_m: 0.1}
edges:
  - {source: s_approach, target: s_contact}
  - {source: s_contact, target: s_retreat}
"""

# name -> (old text, new text, expected problems as "LINE:COL: FIELD: MESSAGE"), lines of BASE
CASES: dict[str, tuple[str, str, list[str]]] = {
    "unknown_key": (
        "      shape: box",
        "      shap: box",
        ["10:7: entities.objects[0].shap: unknown key 'shap' (did you mean 'shape'?)"],
    ),
    "missing_field": (
        "    label: retreat\n",
        "",
        ["32:5: segments[2].label: required field is missing"],
    ),
    "wrong_type": (
        "distance_m: 0.1}",
        "distance_m: far}",
        [
            "38:45: segments[2].goal.distance_m: Input should be a valid number, unable to parse string as a number"
        ],
    ),
    "negative_distance": (
        "distance_m: 0.1}",
        "distance_m: -0.1}",
        ["38:45: segments[2].goal.distance_m: Input should be greater than 0"],
    ),
    "unknown_goal_type": (
        "{type: clearance,",
        "{type: clearence,",
        [
            "38:5: segments[2].goal: unknown type 'clearence', expected one of relative_pose, formation_ring, formation_line, contact, object_pose, zone_by_attribute, clearance (did you mean 'clearance'?)"
        ],
    ),
    "dangling_keypoint": (
        "    end: k2\n",
        "    end: k3\n",
        ["37:5: segments[2].end: unknown keypoint 'k3'"],
    ),
    "dangling_role": (
        "    roles: [pusher]\n    label: retreat",
        "    roles: [pushr]\n    label: retreat",
        ["33:13: segments[2].roles[0]: unknown role 'pushr' (did you mean 'pusher'?)"],
    ),
    "dangling_edge": (
        "target: s_retreat}",
        "target: s_retreat_2}",
        [
            "33:5: segments[2].roles: role 'pusher' would run segments 's_contact' and 's_retreat' at once: add an order edge between them",
            "41:25: edges[1].target: unknown segment 's_retreat_2' (did you mean 's_retreat'?)",
        ],
    ),
    "dangling_goal_entity": (
        "{type: contact, object: box}",
        "{type: contact, object: crate}",
        ["31:27: segments[1].goal.object: unknown entity 'crate'"],
    ),
    "goal_entity_wrong_kind": (
        "{type: contact, object: box}",
        "{type: contact, object: goal}",
        ["31:27: segments[1].goal.object: 'goal' is a zone, contact needs object here"],
    ),
    "cycle": (
        "edges:\n",
        "edges:\n  - {source: s_retreat, target: s_approach}\n",
        [
            "40:5: edges[0]: ordering edges form a cycle: s_approach -> s_contact -> s_retreat -> s_approach"
        ],
    ),
    "unknown_skill": (
        "skill: retreat@1",
        "skill: retret@1",
        [
            "35:5: segments[2].skill: unknown skill 'retret@1' (did you mean 'retreat@1'?); add it to the library or to learn:"
        ],
    ),
    "unknown_skill_version": (
        "skill: retreat@1",
        "skill: retreat@2",
        [
            "35:5: segments[2].skill: unknown skill 'retreat@2' (did you mean 'retreat@1'?); add it to the library or to learn:"
        ],
    ),
    "malformed_skill_ref": (
        "skill: retreat@1",
        "skill: retreat@v1",
        ["35:5: segments[2].skill: String should match pattern '^[a-z][a-z0-9_]*(@[0-9]+)?$'"],
    ),
    "skill_wrong_goal": (
        "skill: retreat@1",
        "skill: move_to_contact@1",
        [
            "35:5: segments[2].skill: skill 'move_to_contact@1' does not accept goal type 'clearance' (accepts: contact)"
        ],
    ),
    "skill_wrong_entity": (
        "    skill: retreat@1\n    start: k1\n    end: k2\n    goal: {type: clearance, reference: box",
        "    skill: detach@1\n    start: k1\n    end: k2\n    goal: {type: clearance, reference: goal",
        ["35:5: segments[2].skill: skill 'detach@1' does not act on zone 'goal' (acts on: object)"],
    ),
    "duplicate_segment": (
        "  - id: s_retreat",
        "  - id: s_contact",
        [
            "32:5: segments[2].id: duplicate segment id 's_contact' (also segments[1])",
            "41:25: edges[1].target: unknown segment 's_retreat'",
        ],
    ),
    "duplicate_entity": (
        "    - id: goal",
        "    - id: box",
        [
            "12:7: entities.zones[0].id: duplicate entity id 'box' (also entities.objects[0])",
            "16:79: keypoints[2].participants[1]: unknown entity 'goal'",
            "24:40: segments[0].goal.toward: unknown entity 'goal'",
        ],
    ),
    "keypoints_out_of_order": (
        "frame: 90, time_s: 3.0",
        "frame: 20, time_s: 0.667",
        [
            "16:14: keypoints[2].frame: keypoint 'k2' (frame 20) comes before 'k1' (frame 30): keypoints must be in time order",
            "37:5: segments[2].end: segment 's_retreat' ends (keypoint 'k2') before it starts (keypoint 'k1')",
        ],
    ),
    "segment_ends_before_start": (
        "    start: k1\n    end: k2\n",
        "    start: k2\n    end: k1\n",
        [
            "37:5: segments[2].end: segment 's_retreat' ends (keypoint 'k1') before it starts (keypoint 'k2')"
        ],
    ),
    "role_runs_two_at_once": (
        "  - {source: s_contact, target: s_retreat}\n",
        "",
        [
            "33:5: segments[2].roles: role 'pusher' would run segments 's_contact' and 's_retreat' at once: add an order edge between them"
        ],
    ),
    "sync_between_ordered": (
        "edges:\n",
        "edges:\n  - {source: s_approach, target: s_retreat, kind: sync}\n",
        [
            "40:45: edges[0].kind: segments 's_approach' and 's_retreat' are ordered, they cannot also start together"
        ],
    ),
    "robot_count_inverted": (
        "robots: {min: 1, max: 2}",
        "robots: {min: 3, max: 2}",
        ["6:7: entities.roles[0].robots: max (2) is below min (3)"],
    ),
    "bad_yaml_syntax": (
        "    goal: {type: contact, object: box}\n",
        "    goal: {type: contact, object: box\n",
        ["32:7: YAML syntax: did not find expected ',' or '}'"],
    ),
    "bad_yaml_indent": (
        "    label: approach\n",
        "   label: approach\n",
        ["20:4: YAML syntax: did not find expected '-' indicator"],
    ),
    "empty_file": (BASE, "", ["1:1: file is empty"]),
    "not_a_mapping": (BASE, "- just\n- a list\n", ["1:1: top level must be a mapping"]),
    "wrong_format_version": (
        "format_version: 1",
        "format_version: 2",
        ["1:1: format_version: Input should be 1"],
    ),
    "learn_unknown_segment": (
        "edges:\n",
        "learn:\n  - skill: push@1\n    segments: [s_push]\nedges:\n",
        ["41:16: learn[0].segments[0]: unknown segment 's_push'"],
    ),
    "distance_past_the_table": (
        "distance_m: 0.1}",
        "distance_m: 100}",
        [
            "38:45: segments[2].goal.distance_m: 100 m: longer than the 0.8 x 0.6 m table (at most 1 m)"
        ],
    ),
    "distance_infinite": (
        "distance_m: 0.1}",
        "distance_m: .inf}",
        ["38:45: segments[2].goal.distance_m: Input should be a finite number"],
    ),
    "robot_count_past_the_simulator": (
        "robots: {min: 1, max: 2}",
        "robots: {min: 1000000000}",
        ["6:16: entities.roles[0].robots.min: 1000000000 robots: the simulator holds at most 10"],
    ),
    "demo_robots_repeated": (
        "    - id: helper\n",
        "    - id: helper\n      demo_robots: [0, 0, 0]\n",
        [
            "8:24: entities.roles[1].demo_robots[1]: demo robot 0 is listed twice (also in this role)",
            "8:27: entities.roles[1].demo_robots[2]: demo robot 0 is listed twice (also in this role)",
        ],
    ),
    "demo_robot_negative": (
        "    - id: helper\n",
        "    - id: helper\n      demo_robots: [-1]\n",
        ["8:21: entities.roles[1].demo_robots[0]: Input should be greater than or equal to 0"],
    ),
    "timeout_is_a_boolean": (
        "distance_m: 0.1}\n",
        "distance_m: 0.1}\n    timeout_s: true\n",
        ["39:5: segments[2].timeout_s: Input should be a number, not true"],
    ),
    "empty_segment": (
        "    start: k0\n    end: k1\n    goal: {type: contact, object: box, toward: goal}",
        "    start: k0\n    end: k0\n    goal: {type: contact, object: box, toward: goal}",
        [
            "23:5: segments[0].end: segment 's_approach' starts and ends at keypoint 'k0' at frame 0: it spans nothing; end it at a later keypoint"
        ],
    ),
    "billion_laughs": (
        BASE,
        "".join(
            f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}" if i else "lol"] * 9) + "]\n"
            for i in range(9)
        ),
        [
            "6:10: aliases expand to more than 100,000 nodes (the most lfdc reads; nested aliases multiply)"
        ],
    ),
    "nested_too_deep": (
        BASE,
        "task: " + "[" * 40 + "]" * 40 + "\n",
        ["1:38: nested deeper than 32 levels"],
    ),
}


def main() -> None:
    HERE.mkdir(exist_ok=True)
    for old in HERE.glob("*.yaml"):
        old.unlink()
    for name, (old, new, expected) in CASES.items():
        if old not in BASE:
            raise SystemExit(f"{name}: base text not found")
        body = BASE.replace(old, new, 1)
        # Expectations go last so they do not shift the lines they name.
        footer = "".join(f"# expect: {line}\n" for line in expected)
        (HERE / f"{name}.yaml").write_text(body + footer)


if __name__ == "__main__":
    main()
