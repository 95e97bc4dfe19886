# Table II as printed, columns 1 and 2 ("C-shape", "C-shape w/moving head": the same values),
# for law B (GSTA + HOSMO), with the HOSMO as the paper ran it in simulation: its printed gains
# 6 L^(1/3), 11 L^(1/2), 6 L (Eq. 28, from its ref. [34]) and L = 0.1. Used by the table2_*
# scenarios only. The shipped C-shape cases use gains/c_shape.yaml instead, whose `hosmo:`
# section departs from this one (and says why); this file is the paper's configuration, so that
# the departure can be measured against it (scenarios/table2_c_shape*_gsta_hosmo.yaml).
#
# ROS 2 parameter file layered over gsta_controller.yaml and hosmo.yaml; one value broadcast to
# every state component (Table II gives one value per column).
/**/gsta_controller:
  ros__parameters:
    # k1 of Eq. (20): Table II, columns 1 and 2.
    k1: [1.0]
    # k2 of Eq. (20): Table II, columns 1 and 2.
    k2: [0.0006]
    # beta_GSTA of Eq. (21): Table II, columns 1 and 2.
    beta: [24.0]
/**/hosmo:
  ros__parameters:
    # The printed gain set 6 L^(1/3), 11 L^(1/2), 6 L of Eq. (28) (stated here, not left to
    # hosmo.yaml's default, so that this file stays the paper's whatever that default becomes).
    gains: paper
    # L of Eq. (28): Table II, columns 1 and 2 (simulation value; Sec. VI-D: 0.01 in the tank).
    L: [0.1]
