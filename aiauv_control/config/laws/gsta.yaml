# Law `gsta` (law A, Sec. III-A: quaternion attitude, measured or EKF velocities): its own
# parameters, parameters of the gsta_controller node (the node declares them when `law` is
# `gsta`; aiauv_control.laws). A scenario's gains file (config/gains/*.yaml) is layered on top.
# Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # Proportional gain k1 of Eq. (20) [N or N m per sigma^(1/2)]: one value per state
    # component (x, y, z, roll, pitch, yaw, joint_1..joint_n-1) or ONE value (a number or a
    # one-element list) for all; u_gsta is a force/moment-like quantity (tau = T^-1 u, Eq. 25).
    # Default: Table II, C-shape column (a scenario's gains file sets its own).
    k1: [1.0]
    # Integrator gain k2 of Eq. (20) [units of u per s], 1 or 6+(n-1) values; Table II: 0.0006
    # for every case.
    k2: [0.0006]
    # Linear-growth gain beta_GSTA of Eq. (21) [1/unit of sigma], 1 or 6+(n-1) values; Table II
    # C-shape: 24.
    beta: [24.0]
    # Anti-windup by conditional integration: hold a DOF's integrator while the allocation
    # cannot deliver its demand and the update points further into it (gsta.py docstring).
    antiwindup: true
    # Allocation-error component [N or N m] above which a base DOF counts as saturated: well
    # above the QP's numerical residual (~1e-9 N), well below a newton of real shortfall.
    windup_threshold: 0.01
    # Scalar part of the error quaternion below which (error near 180 deg) the transpose
    # replaces the inverse of the attitude block of T (Eq. 25); 0.1 = errors beyond ~169 deg.
    attitude_eta_min: 0.1
