# Paper case: I-shape, law gsta (Sec. V-B3, Fig. 4e); roll is unactuated in this shape.
scenario:
  extends: _i_shape.yaml
  name: i_shape_gsta
  description: "I-shape, law gsta, Sec. V"
