steps:
  - {id: A7, kind: static, up: [0.7071067811865475, -0.7071067811865475, 0], north: [0, 0, 1]}
  - {id: R, kind: rotation, axis: east, angle_deg: 1e300}
  - {id: A7, kind: static, up: [2, 0, 0], north: [0.01, 3, 0]}
  - {id: B, kind: static, up: [0, 0, 0], north: [1, 1, 0]}
  - {id: C, kind: turn, axis: west, angle_deg: .nan}
  - [not, a, map]
