# The fuzz suite's base task: the intruder example with a source demo and keypoint features,
# so every field the physical-sanity checks read is present. It validates clean.
format_version: 1
task: intruder_attack
family: intruder_attack
source:
  video: demo.mp4
  sha256: 0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef
  fps: 30.0
  frame_count: 300
  image_size: [640, 480]
  homography: [[0.0015, 0.0, -0.08], [0.0, -0.0015, 0.66], [0.0, 0.0, 1.0]]
compiled_with:
  robot_size_m: 0.04
entities:
  roles:
    - id: encircler
      robots: {min: 2}
      demo_robots: [0, 1, 2]
  objects:
    - id: intruder
      kind: intruder
keypoints:
  - {id: k_start, frame: 0, time_s: 0.0, type: boundary, event: start}
  - id: k_intruder_appears
    frame: 45
    time_s: 1.5
    type: behaviour_trigger
    event: appear
    participants: [intruder]
    features:
      - {robot: 0, role: encircler, object: intruder, object_rel_m: [0.1, 0.05], robot_abs_m: [0.2, 0.3]}
      - {robot: 1, role: encircler, object: intruder, robot_near: true, robot_abs_m: [0.5, 0.3]}
  - {id: k_ring_formed, frame: 240, time_s: 8.0, type: robot_robot, event: begin, participants: [encircler]}
segments:
  - id: s_encircle
    roles: [encircler]
    label: approach
    skill: approach@1
    start: k_intruder_appears
    end: k_ring_formed
    goal: {type: formation_ring, target: intruder, radius_m: 0.12, tolerance_m: 0.02, face_target: true}
    timeout_s: 30.0
