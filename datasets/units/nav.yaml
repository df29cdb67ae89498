# A navigation-grade unit (FOG gyros, pendulous accelerometers): the
# simulator's nav preset with a small bias instability and g known to 1 mGal.
noise:
  arw_deg_sqrt_h: 0.005      # gyro angle random walk
  vrw_mps_sqrt_h: 0.01       # accelerometer velocity random walk
bias_instability:            # first-order Gauss-Markov, stationary 1-sigma
  acc_ug: 2.0
  gyro_deg_h: 0.002
  tau_s: 300
expected:                    # typical 1-sigma magnitudes of the parameters (SI)
  acc_bias_mps2: 1.0e-3
  acc_scale: 3.0e-4
  acc_misalign_rad: 1.454441e-4     # 30 arcsec
  gyro_bias_radps: 1.454441e-6      # 0.3 deg/h
  gyro_scale: 1.0e-4
  gyro_misalign_rad: 7.27221e-5     # 15 arcsec
gravity_sigma_mgal: 1.0      # knowledge of local g
rate_hz: 100
site:
  latitude_deg: 56.84
  height_m: 270.0
