# Table II gains, columns "C-shape" and "C-shape w/moving head" (identical), used with BOTH
# laws (reference README: the C-shapes share the gains; Sec. V-C's "different gains for the two
# control schemes" is the I-shape's pair of columns). Simulation value L = 0.1 (Sec. V-C: 0.01,
# the experiments' value, chattered in simulation).
#
# ROS 2 parameter file layered over gsta_controller.yaml and hosmo.yaml. Gain arrays have one
# value per state component (x, y, z, roll, pitch, yaw, joint_1..) or ONE value broadcast to all
# (Table II gives one value per case).
gsta_controller:
  ros__parameters:
    # k1 of Eq. (20), Table II.
    k1: [1.0]
    # k2 of Eq. (20), Table II.
    k2: [0.0006]
    # beta_GSTA of Eq. (21), Table II.
    beta: [24.0]
hosmo:
  ros__parameters:
    # HOSMO gain constant L of Eq. (28) (k1 = 6 L^(1/3), k2 = 11 L^(1/2), k3 = 6 L), Table II; one value broadcast to all states.
    L: [0.1]
