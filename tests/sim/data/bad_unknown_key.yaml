robots:
  - id: 0
    x: 0.20
    y: 0.30
    heading: 1.0
