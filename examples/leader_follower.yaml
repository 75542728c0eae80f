# yaml-language-server: $schema=../lfdc/dsl/schema/task-v1.schema.json
# Leader follower: the team lines up behind a moving leader and keeps the line.
format_version: 1
task: leader_follower
family: leader_follower
description: Follow the leader in a line, one robot every 8 cm.
entities:
  roles:
    - id: follower
      robots: {min: 1}
      demo_robots: [0, 1, 2]
  objects:
    - id: leader
      kind: leader
keypoints:
  - id: k_start
    frame: 0
    time_s: 0.0
    type: boundary
    event: start
  - id: k_leader_moves        # behaviour trigger: the leader starts to move
    frame: 30
    time_s: 1.0
    type: behaviour_trigger
    event: start_moving
    participants: [leader]
  - id: k_end
    frame: 600
    time_s: 20.0
    type: boundary
    event: end
segments:
  # the line is re-planned as the leader moves; the segment holds it until the end
  - id: s_follow
    roles: [follower]
    label: approach
    skill: approach@1
    start: k_leader_moves
    end: k_end
    goal:
      type: formation_line
      leader: leader
      spacing_m: 0.08
      tolerance_m: 0.03
    timeout_s: 60.0
