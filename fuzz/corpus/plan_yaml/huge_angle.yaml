steps:
  - {id: A, kind: static, up: [0, 1, 0], north: [1, 0, 0]}
  - {id: R, kind: rotation, axis: east, angle_deg: 1e300}
  - {id: B, kind: static, up: [0, -1, 0], north: [1, 0, 0]}
