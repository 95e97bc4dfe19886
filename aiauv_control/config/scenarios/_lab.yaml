# The Sec. VI lab variant's imperfections (not a runnable case, and no extends: a mixin listed
# after a shape's base, `extends: [_i_shape.yaml, _lab.yaml]`): the plant's and the mocap's own
# defaults (thruster lag, rate limit, working volume; plant.yaml, mocap.yaml) given back where
# _sec_v.yaml had idealised them (a null removes that override), and the tank's measured or
# assumed imperfections below. One file for every shape's lab case.
scenario:
  estimator: ekf
  overrides:
    plant:
      thruster_time_constant: null
      thruster_rate_limit: null
      # Thrust transport delay [s]: the paper reports thruster delays (Sec. VI-D, VI-E) without a
      # figure; 0.1 s covers the UDP -> LabVIEW -> fibre chain of Fig. 8 plus spin-up (assumed).
      thruster_delay: 0.1
    mocap:
      volume_enabled: null
      # Qualisys underwater: 100 Hz, ~1 frame latency; "additional measurement noise" was seen
      # in the tank (Sec. VI-E): 1 mm / 0.2 deg instead of the 0.5 mm / 0.1 deg defaults, and
      # outliers twice as often.
      # The EKF's measurement noise follows these two values (scenario.py sets the ekf's
      # position_noise_std / orientation_noise_std from them; an ekf value set here too must
      # agree within 10 %): with the ekf.yaml defaults (half the noise) the filter's gate
      # rejected 26 % of the poses (1551 of 6000 in 60 s) instead of the 0.2 % outliers.
      rate: 100.0
      latency: 0.01
      position_noise_std: 0.001
      orientation_noise_std: 0.0035
      outlier_probability: 0.002
