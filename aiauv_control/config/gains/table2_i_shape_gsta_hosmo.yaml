# Table II as printed, column 4 ("I-shape" with GSTA + HOSMO, law B; column 3 is law A's, see
# gains/i_shape_gsta.yaml), with the HOSMO as the paper ran it in simulation: its printed gains
# 6 L^(1/3), 11 L^(1/2), 6 L (Eq. 28, from its ref. [34]) and L = 0.1. Used by
# scenarios/table2_i_shape_gsta_hosmo.yaml only. The shipped I-shape law-B case uses
# gains/i_shape_gsta_hosmo.yaml instead, whose `hosmo:` section departs from this one (and says
# why); this file is the paper's configuration, so that the departure can be measured against it.
#
# ROS 2 parameter file layered over gsta_controller.yaml and hosmo.yaml; one value broadcast to
# every state component.
/**/gsta_controller:
  ros__parameters:
    # k1 of Eq. (20): Table II, column 4 (lower than law A's 2: Sec. V-C).
    k1: [1.0]
    # k2 of Eq. (20): Table II, column 4.
    k2: [0.0006]
    # beta_GSTA of Eq. (21): Table II, column 4 (lower than law A's 12: Sec. V-C).
    beta: [3.0]
/**/hosmo:
  ros__parameters:
    # The printed gain set 6 L^(1/3), 11 L^(1/2), 6 L of Eq. (28) (stated here, not left to
    # hosmo.yaml's default, so that this file stays the paper's whatever that default becomes).
    gains: paper
    # L of Eq. (28): Table II, column 4.
    L: [0.1]
