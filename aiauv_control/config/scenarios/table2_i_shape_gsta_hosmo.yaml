# Table II, column 4, as printed: I-shape, law gsta_hosmo (Sec. V-B3), the HOSMO with the
# paper's printed gains and L = 0.1, under the Sec. V conditions; roll is unactuated in this
# shape. The same case as i_shape_gsta_hosmo.yaml except for the gains file (whose hosmo section
# departs from Table II); kept to measure that departure against the paper's configuration.
scenario:
  extends: _i_shape.yaml
  name: table2_i_shape_gsta_hosmo
  description: "DESCRIPTION"
  law: gsta_hosmo
  estimator: hosmo
  # Table II column 4: k1 1, k2 0.0006, beta 3; HOSMO gains: paper, L 0.1.
  gains_file: gains/table2_i_shape_gsta_hosmo.yaml
