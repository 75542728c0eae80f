# yaml-language-server: $schema=../lfdc/dsl/schema/task-v1.schema.json
# Object rotate: two robots push on opposite corners to turn a box half a turn.
format_version: 1
task: object_rotate
family: object_rotate
description: Two robots turn the box by 180 degrees (within 2 degrees) in place.
entities:
  roles:
    - id: pushers
      robots: {min: 2, max: 2}
      demo_robots: [0, 1]
  objects:
    - id: box
      kind: object
      shape: box
keypoints:
  - {id: k_start, frame: 0, time_s: 0.0, type: boundary, event: start}
  - id: k_contact             # both pushers touch the box
    frame: 150
    time_s: 5.0
    type: object_robot
    event: begin
    participants: [pushers, box]
  - id: k_box_moves
    frame: 160
    time_s: 5.333
    type: behaviour_trigger
    event: start_moving
    participants: [box]
  - id: k_box_turned          # the box stops, half a turn from where it started
    frame: 480
    time_s: 16.0
    type: behaviour_trigger
    event: stop_moving
    participants: [box]
  - id: k_released
    frame: 500
    time_s: 16.667
    type: object_robot
    event: end
    participants: [pushers, box]
  - {id: k_end, frame: 560, time_s: 18.667, type: boundary, event: end}
segments:
  # drive to the pre-contact points behind the box, on the side away from the zone
  - id: s_approach
    roles: [pushers]
    label: approach
    skill: approach@1
    start: k_start
    end: k_contact
    goal: {type: contact, object: box, mode: rotate, standoff_m: 0.03}
  # creep in until touching the box
  - id: s_contact
    roles: [pushers]
    label: move_to_contact
    skill: move_to_contact@1
    start: k_start
    end: k_contact
    goal: {type: contact, object: box, mode: rotate}
  # the new contact skill: turn the box half a turn (learned with SAC)
  - id: s_rotate
    roles: [pushers]
    label: rotate
    skill: rotate@1
    start: k_contact
    end: k_box_turned
    goal:
      type: object_pose
      object: box
      reference: box          # relative to the box's own pose at the segment's start
      rotation_rad: 3.14159
      rotation_tolerance_rad: 0.0349
      position_tolerance_m: 0.05
    timeout_s: 60.0
  - id: s_detach
    roles: [pushers]
    label: detach
    skill: detach@1
    start: k_box_turned
    end: k_released
    goal: {type: clearance, reference: box, distance_m: 0.03}
  - id: s_retreat
    roles: [pushers]
    label: retreat
    skill: retreat@1
    start: k_released
    end: k_end
    goal: {type: clearance, reference: box, distance_m: 0.1}
edges:
  - {source: s_approach, target: s_contact}
  - {source: s_contact, target: s_rotate, at: k_contact}
  - {source: s_rotate, target: s_detach, at: k_box_turned}
  - {source: s_detach, target: s_retreat, at: k_released}
learn:
  - skill: rotate@1
    segments: [s_rotate]
    reward: {w1_classifier: 1.0, w2_keypoint: 0.1, w3_failure: 1.0, keypoints: [k_box_turned]}
    classifier_demos: 50
