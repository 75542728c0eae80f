robots:
  - id: 0
    x: 0.20
    y: 0.30
objects:
  - id: box
    colour: red
    size_m: 0.08
    x: 0.78
    y: 0.30
