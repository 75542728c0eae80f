# yaml-language-server: $schema=../lfdc/dsl/schema/task-v1.schema.json
# Colour sorting: two robots push four objects, one after another, each into the zone of
# its own colour. Reuses the transport skill; the zone is chosen by the object's colour.
format_version: 1
task: colour_sorting
family: colour_sorting
description: Sort four objects into the zones of their colours.
entities:
  roles:
    - id: pushers
      robots: {min: 2, max: 2}
      demo_robots: [0, 1]
  objects:
    - {id: item_1, kind: object}   # any colour: the goal zone follows it
    - {id: item_2, kind: object}   # any colour: the goal zone follows it
    - {id: item_3, kind: object}   # any colour: the goal zone follows it
    - {id: item_4, kind: object}   # any colour: the goal zone follows it
  zones:
    - id: zones               # every zone of the scene; each object picks its colour's
keypoints:
  - {id: k_start, frame: 0, time_s: 0.0, type: boundary, event: start}
  - {id: k_contact_1, frame: 120, time_s: 4.000, type: object_robot, event: begin, participants: [pushers, item_1]}
  - {id: k_sorted_1, frame: 360, time_s: 12.000, type: object_object, event: begin, participants: [item_1, zones]}
  - {id: k_released_1, frame: 390, time_s: 13.000, type: object_robot, event: end, participants: [pushers, item_1]}
  - {id: k_contact_2, frame: 510, time_s: 17.000, type: object_robot, event: begin, participants: [pushers, item_2]}
  - {id: k_sorted_2, frame: 750, time_s: 25.000, type: object_object, event: begin, participants: [item_2, zones]}
  - {id: k_released_2, frame: 780, time_s: 26.000, type: object_robot, event: end, participants: [pushers, item_2]}
  - {id: k_contact_3, frame: 900, time_s: 30.000, type: object_robot, event: begin, participants: [pushers, item_3]}
  - {id: k_sorted_3, frame: 1140, time_s: 38.000, type: object_object, event: begin, participants: [item_3, zones]}
  - {id: k_released_3, frame: 1170, time_s: 39.000, type: object_robot, event: end, participants: [pushers, item_3]}
  - {id: k_contact_4, frame: 1290, time_s: 43.000, type: object_robot, event: begin, participants: [pushers, item_4]}
  - {id: k_sorted_4, frame: 1530, time_s: 51.000, type: object_object, event: begin, participants: [item_4, zones]}
  - {id: k_released_4, frame: 1560, time_s: 52.000, type: object_robot, event: end, participants: [pushers, item_4]}
  - {id: k_end, frame: 1590, time_s: 53.000, type: boundary, event: end}
segments:
  # object 1: drive behind it, on the side away from its zone
  - id: s_approach_1
    roles: [pushers]
    label: approach
    skill: approach@1
    start: k_start
    end: k_contact_1
    goal: {type: contact, object: item_1, toward: zones, standoff_m: 0.03}
  - id: s_contact_1
    roles: [pushers]
    label: move_to_contact
    skill: move_to_contact@1
    start: k_start
    end: k_contact_1
    goal: {type: contact, object: item_1, toward: zones}
  # push it into the zone of its colour
  - id: s_transport_1
    roles: [pushers]
    label: transport
    skill: transport@1
    start: k_contact_1
    end: k_sorted_1
    goal: {type: zone_by_attribute, object: item_1, attribute: colour, zones: zones}
  - id: s_detach_1
    roles: [pushers]
    label: detach
    skill: detach@1
    start: k_sorted_1
    end: k_released_1
    goal: {type: clearance, reference: item_1, distance_m: 0.03}
  - id: s_retreat_1
    roles: [pushers]
    label: retreat
    skill: retreat@1
    start: k_released_1
    end: k_contact_2   # it ends when the next push begins
    goal: {type: clearance, reference: item_1, distance_m: 0.08}
  # object 2: drive behind it, on the side away from its zone
  - id: s_approach_2
    roles: [pushers]
    label: approach
    skill: approach@1
    start: k_released_1
    end: k_contact_2
    goal: {type: contact, object: item_2, toward: zones, standoff_m: 0.03}
  - id: s_contact_2
    roles: [pushers]
    label: move_to_contact
    skill: move_to_contact@1
    start: k_released_1
    end: k_contact_2
    goal: {type: contact, object: item_2, toward: zones}
  # push it into the zone of its colour
  - id: s_transport_2
    roles: [pushers]
    label: transport
    skill: transport@1
    start: k_contact_2
    end: k_sorted_2
    goal: {type: zone_by_attribute, object: item_2, attribute: colour, zones: zones}
  - id: s_detach_2
    roles: [pushers]
    label: detach
    skill: detach@1
    start: k_sorted_2
    end: k_released_2
    goal: {type: clearance, reference: item_2, distance_m: 0.03}
  - id: s_retreat_2
    roles: [pushers]
    label: retreat
    skill: retreat@1
    start: k_released_2
    end: k_contact_3   # it ends when the next push begins
    goal: {type: clearance, reference: item_2, distance_m: 0.08}
  # object 3: drive behind it, on the side away from its zone
  - id: s_approach_3
    roles: [pushers]
    label: approach
    skill: approach@1
    start: k_released_2
    end: k_contact_3
    goal: {type: contact, object: item_3, toward: zones, standoff_m: 0.03}
  - id: s_contact_3
    roles: [pushers]
    label: move_to_contact
    skill: move_to_contact@1
    start: k_released_2
    end: k_contact_3
    goal: {type: contact, object: item_3, toward: zones}
  # push it into the zone of its colour
  - id: s_transport_3
    roles: [pushers]
    label: transport
    skill: transport@1
    start: k_contact_3
    end: k_sorted_3
    goal: {type: zone_by_attribute, object: item_3, attribute: colour, zones: zones}
  - id: s_detach_3
    roles: [pushers]
    label: detach
    skill: detach@1
    start: k_sorted_3
    end: k_released_3
    goal: {type: clearance, reference: item_3, distance_m: 0.03}
  - id: s_retreat_3
    roles: [pushers]
    label: retreat
    skill: retreat@1
    start: k_released_3
    end: k_contact_4   # it ends when the next push begins
    goal: {type: clearance, reference: item_3, distance_m: 0.08}
  # object 4: drive behind it, on the side away from its zone
  - id: s_approach_4
    roles: [pushers]
    label: approach
    skill: approach@1
    start: k_released_3
    end: k_contact_4
    goal: {type: contact, object: item_4, toward: zones, standoff_m: 0.03}
  - id: s_contact_4
    roles: [pushers]
    label: move_to_contact
    skill: move_to_contact@1
    start: k_released_3
    end: k_contact_4
    goal: {type: contact, object: item_4, toward: zones}
  # push it into the zone of its colour
  - id: s_transport_4
    roles: [pushers]
    label: transport
    skill: transport@1
    start: k_contact_4
    end: k_sorted_4
    goal: {type: zone_by_attribute, object: item_4, attribute: colour, zones: zones}
  - id: s_detach_4
    roles: [pushers]
    label: detach
    skill: detach@1
    start: k_sorted_4
    end: k_released_4
    goal: {type: clearance, reference: item_4, distance_m: 0.03}
  - id: s_retreat_4
    roles: [pushers]
    label: retreat
    skill: retreat@1
    start: k_released_4
    end: k_end
    goal: {type: clearance, reference: item_4, distance_m: 0.08}
edges:
  - {source: s_approach_1, target: s_contact_1}
  - {source: s_contact_1, target: s_transport_1}
  - {source: s_transport_1, target: s_detach_1}
  - {source: s_detach_1, target: s_retreat_1}
  - {source: s_retreat_1, target: s_approach_2}
  - {source: s_approach_2, target: s_contact_2}
  - {source: s_contact_2, target: s_transport_2}
  - {source: s_transport_2, target: s_detach_2}
  - {source: s_detach_2, target: s_retreat_2}
  - {source: s_retreat_2, target: s_approach_3}
  - {source: s_approach_3, target: s_contact_3}
  - {source: s_contact_3, target: s_transport_3}
  - {source: s_transport_3, target: s_detach_3}
  - {source: s_detach_3, target: s_retreat_3}
  - {source: s_retreat_3, target: s_approach_4}
  - {source: s_approach_4, target: s_contact_4}
  - {source: s_contact_4, target: s_transport_4}
  - {source: s_transport_4, target: s_detach_4}
  - {source: s_detach_4, target: s_retreat_4}
learn:
  - skill: transport@1        # reused from the library when it is there already
    segments: [s_transport_1, s_transport_2, s_transport_3, s_transport_4]
