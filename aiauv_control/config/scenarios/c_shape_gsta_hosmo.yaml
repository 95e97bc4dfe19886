# Paper case: C-shape, law gsta_hosmo (Sec. V-B1, Fig. 4/5).
scenario:
  extends: _sec_v.yaml
  name: c_shape_gsta_hosmo
  description: "C-shape, law gsta_hosmo, Sec. V"
  law: gsta_hosmo
  estimator: hosmo
