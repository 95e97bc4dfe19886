# Table II gains, column "I-shape" with law A (GSTA alone: "HOSMO not used", so no hosmo
# section). ROS 2 parameter file layered over gsta_controller.yaml; one value broadcast to all
# state components.
/**/gsta_controller:
  ros__parameters:
    # k1 of Eq. (20), Table II.
    k1: [2.0]
    # k2 of Eq. (20), Table II.
    k2: [0.0006]
    # beta_GSTA of Eq. (21), Table II.
    beta: [12.0]
