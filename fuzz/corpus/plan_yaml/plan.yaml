steps:
  - id: S1P0
    kind: static
    up: [0, 1, 0]
    north: [1, 0, 0]
  - id: S1R1
    kind: rotation
    axis: north
    angle_deg: 180
  - id: S1P1
    kind: static
    up: [0, -1, 0]
    north: [1, 0, 0]
  - id: S1R2
    kind: rotation
    axis: up
    angle_deg: -90
  - id: S1P2
    kind: static
    up: [0, -1, 0]
    north: [0, 0, -1]
