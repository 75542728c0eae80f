objects:
  - id: box
    colour: rde
    size_m: 0.08
    x: 0.40
    y: 0.30
