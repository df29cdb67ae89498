steps:
  - id: A1
    kind: static
    up: [1, 0, 0]
    north: [0, 1, 0]
  - id: A2
    kind: static
    up: [-1, 0, 0]
    north: [0, 1, 0]
  - id: A3
    kind: static
    up: [0, 1, 0]
    north: [0, 0, 1]
  - id: A4
    kind: static
    up: [0, -1, 0]
    north: [0, 0, 1]
  - id: A5
    kind: static
    up: [0, 0, 1]
    north: [1, 0, 0]
  - id: A6
    kind: static
    up: [0, 0, -1]
    north: [1, 0, 0]
  - id: A7
    kind: static
    up: [0.7071067811865475, -0.7071067811865475, 0]
    north: [0, 0, 1]
  - id: A8
    kind: static
    up: [0.7071067811865475, 0, -0.7071067811865475]
    north: [0, 1, 0]
  - id: A9
    kind: static
    up: [0, 0.7071067811865475, -0.7071067811865475]
    north: [1, 0, 0]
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
    angle_deg: 180
  - id: S1P2
    kind: static
    up: [0, -1, 0]
    north: [-1, 0, 0]
  - id: S1R3
    kind: rotation
    axis: north
    angle_deg: 180
  - id: S1P3
    kind: static
    up: [0, 1, 0]
    north: [-1, 0, 0]
  - id: S2P0
    kind: static
    up: [0, 0, 1]
    north: [0, 1, 0]
  - id: S2R1
    kind: rotation
    axis: north
    angle_deg: 180
  - id: S2P1
    kind: static
    up: [0, 0, -1]
    north: [0, 1, 0]
  - id: S2R2
    kind: rotation
    axis: up
    angle_deg: 180
  - id: S2P2
    kind: static
    up: [0, 0, -1]
    north: [0, -1, 0]
  - id: S2R3
    kind: rotation
    axis: north
    angle_deg: 180
  - id: S2P3
    kind: static
    up: [0, 0, 1]
    north: [0, -1, 0]
  - id: S3P0
    kind: static
    up: [1, 0, 0]
    north: [0, 0, 1]
  - id: S3R1
    kind: rotation
    axis: north
    angle_deg: 180
  - id: S3P1
    kind: static
    up: [-1, 0, 0]
    north: [0, 0, 1]
  - id: S3R2
    kind: rotation
    axis: up
    angle_deg: 180
  - id: S3P2
    kind: static
    up: [-1, 0, 0]
    north: [0, 0, -1]
  - id: S3R3
    kind: rotation
    axis: north
    angle_deg: 180
  - id: S3P3
    kind: static
    up: [1, 0, 0]
    north: [0, 0, -1]
