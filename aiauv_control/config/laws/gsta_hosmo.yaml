# Law `gsta_hosmo` (law B, Sec. III-B: Euler angles, the HOSMO's estimates): its own
# parameters, parameters of the gsta_controller node (the node declares them when `law` is
# `gsta_hosmo`; aiauv_control.laws). A scenario's gains file (config/gains/*.yaml) is layered
# on top. Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # Proportional gain k1 of Eq. (20) [m/s^2 or rad/s^2 per sigma^(1/2)]: one value per state
    # component (x, y, z, roll, pitch, yaw, joint_1..joint_n-1) or ONE value (a number or a
    # one-element list) for all; u_gsta is an acceleration (tau = M J^-1 (...), Eq. 34).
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
    # |cos(theta)| below which J(eta2) of Eq. (13) is treated as singular and the pitch used in
    # it is clamped and flagged (euler_singular). 0.1 = beyond 84.3 deg, where the 1/cos(theta)
    # rows of J_k,o^-1 already amplify the HOSMO's attitude error 10x: a reference that pitches
    # the base to 85 deg is clamped there, not followed into the singularity.
    euler_cos_min: 0.1
    # With joint_model 'torque' only: use the joint torques measured in joint_states.effort in
    # tau_q of the base-wrench solution (Schur complement), since they are known; false = zero
    # (their effect is then left to x3_hat).
    use_joint_torque: true
    # How the joints enter the law's model, the same choice as the HOSMO's joint_model:
    # 'rigid' = held on q_d by the stiff servos (tau_b = M_bb J_b^-1 w_b); 'torque' = driven by
    # the measured torques (tau_b = S J_b^-1 w_b + M_bq M_qq^-1 tau_q, S the Schur complement);
    # 'base_rows' = Eq. (34) read literally, its base rows (tau_b = M_bb J_b^-1 w_b + M_bq w_q,
    # w_q the joint rows of w; one-process runs only, the hosmo node needs w_q).
    # 'rigid': with 'torque' the loop oscillated in yaw on the stiff Eelume joints.
    joint_model: rigid
    # desired_x and the base gains (M(q), J_b, S) by the compiled fast path of law_b instead of
    # the numpy references (as the HOSMO's compiled_kernels: false keeps the results bit for
    # bit, true is faster and differs by floating-point reordering).
    compiled_kernels: false
