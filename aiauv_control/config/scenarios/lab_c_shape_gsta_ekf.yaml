# Sec. VI lab variant: C-shape, law gsta with the EKF on Qualisys poses, thruster delay: the
# C-shape of _base.yaml with the tank's imperfections of _lab.yaml, not _sec_v.yaml's ideal ones.
scenario:
  extends: [_base.yaml, _lab.yaml]
  name: lab_c_shape_gsta_ekf
  description: "C-shape, law gsta, EKF velocities from mocap (Sec. VI-B), thruster delay"
  overrides:
    hosmo:
      # Sec. VI-D: the experiments used L = 0.01 for the C-shapes (0.1 in simulation); with the
      # printed gain set of gains/c_shape.yaml this is Table II's experimental HOSMO as printed.
      # Unused by law gsta; kept so that `--law gsta_hosmo --estimator hosmo` on this file is
      # the paper's lab case (it chatters here: docs/results.md, the suite's lab rows). The gain
      # set is named here too, so that it stays the printed one whatever the gains file says.
      # (scripts/compare.sh removes it: its law-B lab rows are the shipped law B.)
      gains: paper
      L: [0.01]
