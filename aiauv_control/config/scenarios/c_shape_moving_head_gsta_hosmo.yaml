# Paper case: C-shape with moving head, law gsta_hosmo (Sec. V-B2, Fig. 5c). With the HOSMO the
# paper's z also changes at 100 s:
#   z : -0.7 -> -1.0 m at 100 s [z_paper -1 -> -0.7] -> -1.2 m at 300 s [-0.5]
#       -> -0.7 m at 600 s [-1]
scenario:
  extends: _c_shape_moving_head.yaml
  name: c_shape_moving_head_gsta_hosmo
  description: "C-shape with moving head, law gsta_hosmo, Sec. V"
  law: gsta_hosmo
  estimator: hosmo
  reference:
    initial: {z: -0.7}
    changes:
      - {t: 100.0, x: 1.0, y: -0.5, yaw_deg: -30.0, z: -1.0}
      - {t: 300.0, z: -1.2, pitch_deg: -10.0}
      - {t: 450.0, x: 0.5, yaw_deg: 0.0, pitch_deg: 0.0}
      - {t: 600.0, x: 0.0, y: 0.0, z: -0.7}
