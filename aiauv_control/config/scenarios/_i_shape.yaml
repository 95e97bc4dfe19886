# Base of the I-shape cases (Sec. V-B3; not a runnable case): the Sec. V conditions with all
# joints straight, d0 = 1.4 m; roll is unactuated in this shape. z:
#   -0.7 -> -0.9 m at 300 s [z_paper -0.7 -> -0.5] -> -0.7 m at 600 s [-0.7]
# Each case names its own Table II gains file (the I-shape has a column per law).
scenario:
  extends: _sec_v.yaml
  shape: i_shape
  paper_frame: {d0: 1.4}
  reference:
    initial: {z: -0.7}
    changes:
      - {t: 100.0, x: 1.0, y: -0.5, yaw_deg: -30.0}
      - {t: 300.0, z: -0.9, pitch_deg: -10.0}
      - {t: 450.0, x: 0.5, yaw_deg: 0.0, pitch_deg: 0.0}
      - {t: 600.0, x: 0.0, y: 0.0, z: -0.7}
    # Sec. V-B3: all joints straight.
    joint_angles_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
