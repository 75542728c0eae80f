objects:
  - id: box
    colour: red
    size_m: -0.08
    x: 0.40
    y: 0.30
