# Table II gains, column "I-shape" with law B (GSTA + HOSMO): lower gains than law A because the
# HOSMO law was more aggressive and oscillated in the tank (Sec. V-C). ROS 2 parameter file
# layered over gsta_controller.yaml and hosmo.yaml; one value broadcast to all components.
gsta_controller:
  ros__parameters:
    # k1 of Eq. (20), Table II.
    k1: [1.0]
    # k2 of Eq. (20), Table II.
    k2: [0.0006]
    # beta_GSTA of Eq. (21), Table II.
    beta: [3.0]
hosmo:
  ros__parameters:
    # HOSMO gain constant L of Eq. (28), Table II (simulation value).
    L: [0.1]
