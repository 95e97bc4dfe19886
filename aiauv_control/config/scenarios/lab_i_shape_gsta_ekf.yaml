# Lab variant of the I-shape (the paper ran no I-shape in the tank): law gsta with the EKF on
# Qualisys poses, thruster delay; the I-shape of _i_shape.yaml with the imperfections of
# _lab.yaml instead of the Sec. V ideal ones. A held-out case of scripts/compare.sh.
scenario:
  extends: [_i_shape.yaml, _lab.yaml]
  name: lab_i_shape_gsta_ekf
  description: "I-shape, law gsta, EKF velocities from mocap, thruster delay (lab variant)"
