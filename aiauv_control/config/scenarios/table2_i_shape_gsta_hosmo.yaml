# Table II, column 4, as printed: I-shape, law gsta_hosmo (Sec. V-B3), the HOSMO with the
# paper's printed gains and L = 0.1, under the Sec. V conditions; roll is unactuated in this
# shape. The same case as i_shape_gsta_hosmo.yaml except for the gains file (whose hosmo section
# departs from Table II); kept to measure that departure against the paper's configuration.
scenario:
  extends: _i_shape.yaml
  name: table2_i_shape_gsta_hosmo
  description: "Table II column 4 as printed (HOSMO: printed gains, L = 0.1): I-shape, law gsta_hosmo, Sec. V. Chatters here: thrust swings between the +-50 N limits, RMS 43 N, 61 % of thruster samples saturated, 5-15 swings through +-5 N per thruster per second; tracks x, y, z, pitch, yaw within 0.9 mm / 0.26 deg RMS per DOF, but the unactuated roll is shaken to 5.6 deg RMS (14 max) (200 s, one process)"
  law: gsta_hosmo
  estimator: hosmo
  # Table II column 4: k1 1, k2 0.0006, beta 3; HOSMO gains: paper, L 0.1.
  gains_file: gains/table2_i_shape_gsta_hosmo.yaml
