# Table II, column 2, as printed: C-shape with moving head, law gsta_hosmo (Sec. V-B2), the
# HOSMO with the paper's printed gains and L = 0.1, under the Sec. V conditions. The same case
# as c_shape_moving_head_gsta_hosmo.yaml except for the gains file (whose hosmo section departs
# from Table II); kept to measure that departure against the paper's configuration.
scenario:
  extends: _c_shape_moving_head.yaml
  name: table2_c_shape_moving_head_gsta_hosmo
  description: "Table II column 2 as printed (HOSMO: printed gains, L = 0.1): C-shape with moving head, law gsta_hosmo, Sec. V. Chatters here: thrust swings between the +-50 N limits, RMS 34 N, 26 % of thruster samples saturated, 3.5-6.5 swings through +-5 N per thruster per second; tracks within 1.5 mm / 0.35 deg RMS per DOF (200 s, one process)"
  law: gsta_hosmo
  estimator: hosmo
  # Table II column 2 = column 1: k1 1, k2 0.0006, beta 24; HOSMO gains: paper, L 0.1.
  gains_file: gains/table2_c_shape.yaml
  # Law B's z schedule of Fig. 5c, as in c_shape_moving_head_gsta_hosmo.yaml (test_table2.py
  # checks that the two references agree):
  #   z : -0.7 -> -1.0 m at 100 s [z_paper -1 -> -0.7] -> -1.2 m at 300 s [-0.5]
  #       -> -0.7 m at 600 s [-1]
  reference:
    initial: {z: -0.7}
    changes:
      - {t: 100.0, x: 1.0, y: -0.5, yaw_deg: -30.0, z: -1.0}
      - {t: 300.0, z: -1.2, pitch_deg: -10.0}
      - {t: 450.0, x: 0.5, yaw_deg: 0.0, pitch_deg: 0.0}
      - {t: 600.0, x: 0.0, y: 0.0, z: -0.7}
