site:
  latitude_deg: 56.84
  height_m: 270
  gravity_mps2: 9.815787887767936
imu:
  output: increment
  turntable_accuracy_deg: 1.5
  noise:
    arw_deg_sqrt_h: 0.005
    vrw_mps_sqrt_h: 0.01
  gyro_unit: rad
  acc_unit: m/s
  expected:
    acc_bias_mps2: 0.001
    acc_scale: 3e-04
    acc_misalign_rad: 0.000145
    gyro_bias_radps: 1.45e-06
    gyro_scale: 1e-04
    gyro_misalign_rad: 7.27e-05
runs: [run01, run02]
simulation:
  preset: nav
  seed: 2019
  note:
