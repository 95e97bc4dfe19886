# gsta_controller node (aiauv_control): the GSTA tracking laws of Sec. III.
#
# ROS 2 parameter file; the same file is read by aiauv_control.controller.load_controller_params()
# for the one-process run (one source of truth). The Table II gains of a scenario come from a
# config/gains/*.yaml file layered on top of this one (its `/**/gsta_controller:` section).
# Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # 'lockstep' (inputs matched tick by tick, INTERFACES.md "Lockstep") or 'realtime'
    # (compute on each estimate with the newest other inputs).
    mode: lockstep
    # Control law: 'gsta' = law A, Sec. III-A (quaternions, estimated/measured velocities);
    # 'gsta_hosmo' = law B, Sec. III-B (Euler angles, needs estimate/hosmo).
    law: gsta
    # Proportional gain k1 of Eq. (20) [units of u per sigma^(1/2)]: one value per state
    # component (x, y, z, roll, pitch, yaw, joint_1..joint_n-1) or ONE value (a number or a
    # one-element list) for all. Law A: u_gsta is a force/moment-like quantity [N, N m]
    # (tau = T^-1 u, Eq. 25); law B: an acceleration [m/s^2, rad/s^2] (tau = M J^-1 (...),
    # Eq. 34). Default: Table II, C-shape column (a scenario's gains file sets its own).
    k1: [1.0]
    # Integrator gain k2 of Eq. (20) [units of u per s], 1 or 6+(n-1) values; Table II: 0.0006
    # for every case.
    k2: [0.0006]
    # Linear-growth gain beta_GSTA of Eq. (21) [1/unit of sigma], 1 or 6+(n-1) values; Table II
    # C-shape: 24.
    beta: [24.0]
    # Controller period [s] = the plant's control tick (INTERFACES.md default 0.01 s); the GSTA
    # integrator z is advanced by explicit Euler with this step.
    control_period: 0.01
    # The controller's own vehicle model (M(q) for law B); '' = the paper's eelume.yaml.
    vehicle_file: ''
    # Anti-windup by conditional integration: hold a DOF's integrator while the allocation
    # cannot deliver its demand and the update points further into it (gsta.py docstring).
    antiwindup: true
    # Allocation-error component [N or N m] above which a base DOF counts as saturated: well
    # above the QP's numerical residual (~1e-9 N), well below a newton of real shortfall.
    windup_threshold: 0.01
    # Tick time [s] without a good input after which the wrench goes to zero (with an error
    # log); shorter glitches hold the last good output. 0.5 s = 50 ticks: longer than a mocap
    # dropout the EKF bridges, short enough that a dead estimator does not drive the vehicle.
    input_timeout: 0.5
    # An estimate / reference stamped more than this [s] before the tick is stale (rejected,
    # counted). Lockstep stamps are equal; 0.05 s tolerates real-time jitter of a few ticks.
    max_input_age: 0.05
    # Law A: scalar part of the error quaternion below which (error near 180 deg) the transpose
    # replaces the inverse of the attitude block of T (Eq. 25); 0.1 = errors beyond ~169 deg.
    attitude_eta_min: 0.1
    # Law B: |cos(theta)| below which J(eta2) of Eq. (13) is treated as singular and the pitch
    # used in it is clamped and flagged (euler_singular). 0.1 = beyond 84.3 deg, where the
    # 1/cos(theta) rows of J_k,o^-1 already amplify the HOSMO's attitude error 10x: a reference
    # that pitches the base to 85 deg is clamped there, not followed into the singularity.
    euler_cos_min: 0.1
    # Law B with joint_model 'torque' only: use the joint torques measured in
    # joint_states.effort in tau_q of the base-wrench solution (Schur complement), since they are
    # known; false = zero (their effect is then left to x3_hat).
    use_joint_torque: true
    # Law B: how the joints enter its model, the same choice as the HOSMO's joint_model:
    # 'rigid' = held on q_d by the stiff servos (tau_b = M_bb J_b^-1 w_b); 'torque' = driven by
    # the measured torques (tau_b = S J_b^-1 w_b + M_bq M_qq^-1 tau_q, S the Schur complement);
    # 'base_rows' = Eq. (34) read literally, its base rows (tau_b = M_bb J_b^-1 w_b + M_bq w_q,
    # w_q the joint rows of w; one-process runs only, the hosmo node needs w_q).
    # 'rigid': with 'torque' the loop oscillated in yaw on the stiff Eelume joints (README).
    joint_model: rigid
    # Law B: desired_x and the base gains (M(q), J_b, S) by the compiled kernels of
    # law_b_compiled.py instead of the numpy references (as the HOSMO's compiled_kernels: false
    # keeps the results bit for bit, true is faster and differs by floating-point reordering).
    compiled_kernels: false
    # Lockstep watchdog [s of wall time]: waiting longer than this for a missing input after
    # the run started ends the node with an error naming the topic (30 s: far above a tick's
    # compute time on a busy machine, so only a dead peer trips it).
    lockstep_timeout: 30.0
