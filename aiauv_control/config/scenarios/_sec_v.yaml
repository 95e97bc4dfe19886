# Base of the Sec. V simulation cases (not a runnable case): _base.yaml under the paper's
# simulation conditions.
scenario:
  extends: _base.yaml
  # The paper's Sec. V simulation models neither the thrusters nor the pose measurement: its
  # thrust is what the allocation asks (saturated at 50 N) and the HOSMO sees the exact pose.
  # So here: no thruster lag, rate limit or transport delay, and a noise-free, outlier-free
  # mocap without latency in open water (no working volume). The Sec. VI lab variant
  # (lab_c_shape_gsta_ekf.yaml) puts the tank's imperfections back.
  overrides:
    plant:
      thruster_time_constant: 0.0
      thruster_delay: 0.0
      # [N/s] 1e+9 = no rate limit: law B's observer assumes the wrench it commanded was applied
      thruster_rate_limit: 1.0e+9
    mocap:
      latency: 0.0
      position_noise_std: 0.0
      orientation_noise_std: 0.0
      outlier_probability: 0.0
      volume_enabled: false
