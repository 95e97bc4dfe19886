# Table II, column 1, as printed: C-shape, law gsta_hosmo (Sec. V-B1), the HOSMO with the
# paper's printed gains and L = 0.1, under the Sec. V conditions of _sec_v.yaml. The same case
# as c_shape_gsta_hosmo.yaml except for the gains file (whose hosmo section departs from Table
# II); kept to measure that departure against the paper's configuration.
scenario:
  extends: _sec_v.yaml
  name: table2_c_shape_gsta_hosmo
  description: "Table II column 1 as printed (HOSMO: printed gains, L = 0.1): C-shape, law gsta_hosmo, Sec. V. Chatters here: thrust swings between the +-50 N limits, RMS 36 N, 29 % of thruster samples saturated, 3.4-6.2 swings through +-5 N per thruster per second; tracks within 1.3 mm / 0.38 deg RMS per DOF (200 s, one process)"
  law: gsta_hosmo
  estimator: hosmo
  # Table II columns 1-2: k1 1, k2 0.0006, beta 24; HOSMO gains: paper, L 0.1.
  gains_file: gains/table2_c_shape.yaml
