# a minimal valid scene: one robot, one box, one zone
task: object_transport
seed: 4
robots:
  - id: 0
    x: 0.20
    y: 0.30
objects:
  - id: box
    colour: red
    size_m: 0.08
    x: 0.40
    y: 0.30
zones:
  - id: goal
    colour: green
    x: 0.65
    y: 0.30
    width_m: 0.15
    height_m: 0.15
