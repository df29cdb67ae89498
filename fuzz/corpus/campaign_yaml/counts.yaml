# handheld, raw counts
site: {gravity_mps2: 9.81, height_m: -12.5}
imu:
  output: rate
  gyro_unit: counts
  acc_unit: counts
  nominal:
    gyro_offset: [0.5, -1, 2]
    gyro_scale: [1e4, 1e4, 1.0001e4]
    acc_offset: [0, 0, 0]
    acc_scale: [+100, 100, .inf]
runs:
  - &r s1
  - *r
  - ../x
