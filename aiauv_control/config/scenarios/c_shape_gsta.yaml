# Paper case: C-shape, law gsta (Sec. V-B1, Fig. 4/5): the reference and conditions of
# _base.yaml and _sec_v.yaml as they are.
scenario:
  extends: _sec_v.yaml
  name: c_shape_gsta
  description: "C-shape, law gsta, Sec. V"
