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
    skill: retreat@v1
    start: k1
    end: k2
    goal: {type: clearance, reference: box, distance_m: 0.1}
edges:
  - {source: s_approach, target: s_contact}
  - {source: s_contact, target: s_retreat}
# expect: 35:5: segments[2].skill: String should match pattern '^[a-z][a-z0-9_]*(@[0-9]+)?$'
