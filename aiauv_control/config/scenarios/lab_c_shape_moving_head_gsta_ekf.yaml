# Lab variant of the C-shape with moving head (the paper ran none in the tank): law gsta with
# the EKF on Qualisys poses, thruster delay; the shape of _c_shape_moving_head.yaml with the
# imperfections of _lab.yaml instead of the Sec. V ideal ones. A held-out case of
# scripts/compare.sh.
scenario:
  extends: [_c_shape_moving_head.yaml, _lab.yaml]
  name: lab_c_shape_moving_head_gsta_ekf
  description: "C-shape with moving head, law gsta, EKF velocities from mocap, thruster delay (lab variant)"
