# yaml-language-server: $schema=../lfdc/dsl/schema/task-v1.schema.json
# Intruder attack: when an intruder appears, the team surrounds it in an even ring.
# Hand-written example; `lfdc compile` writes files of the same shape from a video.
format_version: 1
task: intruder_attack
family: intruder_attack
description: Encircle the intruder as soon as it appears.
entities:
  roles:
    - id: encircler
      description: every robot takes a slot on the ring
      robots: {min: 2}        # no max: a demo with 3 robots runs with 5
      demo_robots: [0, 1, 2]
  objects:
    - id: intruder
      kind: intruder          # any colour, any shape: bound by kind
keypoints:
  - id: k_start
    frame: 0
    time_s: 0.0
    type: boundary
    event: start
  - id: k_intruder_appears    # behaviour trigger: the artefact enters the scene
    frame: 45
    time_s: 1.5
    type: behaviour_trigger
    event: appear
    participants: [intruder]
  - id: k_ring_formed
    frame: 240
    time_s: 8.0
    type: robot_robot
    event: begin
    participants: [encircler]
segments:
  # every encircler drives to its slot on a ring of 12 cm around the intruder
  - id: s_encircle
    roles: [encircler]
    label: approach
    skill: approach@1
    start: k_intruder_appears
    end: k_ring_formed
    goal:
      type: formation_ring
      target: intruder
      radius_m: 0.12
      tolerance_m: 0.02
    timeout_s: 30.0
