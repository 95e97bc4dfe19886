# Gains of the law gsta_hosmo_quaternion for the C-shape (with and without the moving head),
# derived from law B's gains file c_shape.yaml (Table II, columns C-shape and C-shape w/moving
# head).
# ROS 2 parameter file layered over gsta_controller.yaml, laws/gsta_hosmo_quaternion.yaml
# and hosmo_quaternion.yaml; one value per state component (x, y, z, attitude x, y, z,
# joint_1..joint_8).
#
# Mapping. The position and joint rows of sigma are law B's (m, rad), so their gains are law
# B's. The attitude rows are the vector part of the error quaternion plus 1/2 G w_tilde, which
# for small errors is HALF law B's Euler-angle sigma (eps = sin(angle/2) axis, and near zero
# roll and pitch the Euler rates are the body rates): sigma_q = sigma_e / 2. The same closed
# loop in the new coordinates, u_q(sigma_q) = u_e(2 sigma_q) / 2 with Eqs. (20)-(21), holds
# exactly for
#     k1' = k1 / sqrt(2),   beta' = sqrt(2) beta,   k2' = k2 / 2
# (the 1/2-power term gives k1/sqrt(2); k1 beta sigma stays, so beta grows by sqrt(2); z
# halves, and every term of phi_2 then matches with k2/2).
/**/gsta_controller:
  ros__parameters:
    # k1 of Eq. (20): law B's C-shape value 1.0; attitude rows 1.0 / sqrt(2).
    k1: [1.0, 1.0, 1.0, 0.7071, 0.7071, 0.7071, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    # k2 of Eq. (20): law B's 0.0006; attitude rows 0.0006 / 2.
    k2: [0.0006, 0.0006, 0.0006, 0.0003, 0.0003, 0.0003, 0.0006, 0.0006, 0.0006, 0.0006,
         0.0006, 0.0006, 0.0006, 0.0006]
    # beta_GSTA of Eq. (21): law B's 24.0; attitude rows 24.0 sqrt(2).
    beta: [24.0, 24.0, 24.0, 33.94, 33.94, 33.94, 24.0, 24.0, 24.0, 24.0, 24.0, 24.0, 24.0, 24.0]
/**/hosmo_quaternion:
  ros__parameters:
    # L and the gain set of Eq. (28): those of law B's HOSMO in c_shape.yaml (Table II's
    # printed set, L = 3e-4, with its reason there); the attitude rows are a rotation vector
    # [rad], equal to the Euler-angle error to first order, so the same L bounds the same
    # disturbance.
    gains: paper
    L: [0.0003]
