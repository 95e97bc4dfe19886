# Sec. VI lab variant: C-shape, law gsta with the EKF on Qualisys poses, thruster delay. The
# C-shape of _base.yaml with the plant's and mocap's own defaults (thruster lag, rate limit,
# working volume; mocap.yaml, plant.yaml) and the tank's imperfections below, not _sec_v.yaml's
# ideal ones.
scenario:
  extends: _base.yaml
  name: lab_c_shape_gsta_ekf
  description: "C-shape, law gsta, EKF velocities from mocap (Sec. VI-B), thruster delay"
  estimator: ekf
  overrides:
    plant:
      # Thrust transport delay [s]: the paper reports thruster delays (Sec. VI-D, VI-E) without a
      # figure; 0.1 s covers the UDP -> LabVIEW -> fibre chain of Fig. 8 plus spin-up (assumed).
      thruster_delay: 0.1
    mocap:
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
    hosmo:
      # Sec. VI-D: the experiments used L = 0.01 for the C-shapes (0.1 in simulation); with the
      # printed gain set of gains/c_shape.yaml this is Table II's experimental HOSMO as printed.
      # Unused by law gsta; kept so that `--law gsta_hosmo --estimator hosmo` on this file is
      # the paper's lab case (it chatters here: docs/results.md, the suite's lab rows). The gain
      # set is named here too, so that it stays the printed one whatever the gains file says.
      gains: paper
      L: [0.01]
