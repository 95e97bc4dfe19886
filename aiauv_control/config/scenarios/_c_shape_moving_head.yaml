# Base of the C-shape with moving head (Sec. V-B2; not a runnable case): the Sec. V C-shape,
# deeper (d0 = 1.7 m), with q7, q8 stepping. z (law A's schedule, Fig. 4c):
#   -1.0 -> -1.2 m at 300 s [z_paper -0.7 -> -0.5] -> -1.0 m at 600 s [-0.7]
scenario:
  extends: _sec_v.yaml
  shape: c_shape_moving_head
  paper_frame: {d0: 1.7}
  reference:
    initial: {z: -1.0}
    changes:
      - {t: 100.0, x: 1.0, y: -0.5, yaw_deg: -30.0}
      - {t: 300.0, z: -1.2, pitch_deg: -10.0}
      - {t: 450.0, x: 0.5, yaw_deg: 0.0, pitch_deg: 0.0}
      - {t: 600.0, x: 0.0, y: 0.0, z: -1.0}
    # Sec. V-B2: from t = 50 s, q7 and q8 step every 50 s through [0, 45, 0, -45] and
    # [45, 0, -45, 0] deg (paper frame; signs changed here), repeated, filtered.
    moving_head:
      joints: [7, 8]
      start: 50.0
      period: 50.0
      setpoints_deg: [[0.0, -45.0], [-45.0, 0.0], [0.0, 45.0], [45.0, 0.0]]
