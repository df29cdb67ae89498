# What a navigation-grade calibration must reach (1-sigma), natural units.
sigma:
  acc_bias_ug: 10
  acc_scale_ppm: 10
  acc_misalign_arcsec: 3
  gyro_bias_deg_h: 0.01
  gyro_scale_ppm: 10
  gyro_misalign_arcsec: 3
methods: [joint, sequential, scalar]
iteration: 2
