# Paper case: I-shape, law gsta_hosmo (Sec. V-B3, Fig. 5e); roll is unactuated in this shape.
scenario:
  extends: _i_shape.yaml
  name: i_shape_gsta_hosmo
  description: "I-shape, law gsta_hosmo, Sec. V"
  law: gsta_hosmo
  estimator: hosmo
