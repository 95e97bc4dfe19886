# Paper case: C-shape with moving head, law gsta (Sec. V-B2, Fig. 4c).
scenario:
  extends: _c_shape_moving_head.yaml
  name: c_shape_moving_head_gsta
  description: "C-shape with moving head, law gsta, Sec. V"
