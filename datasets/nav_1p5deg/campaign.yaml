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
  gyro_unit: rad/s
  acc_unit: m/s^2
  expected:
    acc_bias_mps2: 0.001
    acc_scale: 3e-04
    acc_misalign_rad: 0.0001454441043328608
    gyro_bias_radps: 1.4544410433286078e-06
    gyro_scale: 1e-04
    gyro_misalign_rad: 7.27220521664304e-05
runs: [run01, run02, run03]
simulation:
  bias_instability_acc_mps2: 0
  bias_instability_gyro_radps: 0
  bias_tau_s: 300
  generator: simucal simulate
  move_s: 10
  preset: nav
  rate_hz: 50
  roughness_deg: 1.5
  seed: 2019
  spread_bias: 0.3
  spread_other: 0.05
  static_s: 60
  turn_angle_rel: 0.002
  turn_axis_roughness_deg: 0.5
  turn_s: 20
