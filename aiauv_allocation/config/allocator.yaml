# Thruster allocation node `allocator` (aiauv_allocation/allocation.py). ROS 2 parameter file;
# the same file is read by aiauv_allocation.allocation.load_allocator_params() for the
# one-process run (one source of truth). Scenarios override keys of this section.
/**/allocator:
  ros__parameters:
    # 'lockstep' (one output per tick, inputs matched by TickSync) or 'realtime' (compute on
    # every control/wrench with the newest joint_states). Lockstep is the scripts' default.
    mode: lockstep
    # Vehicle file the allocation's T(q) comes from; '' = the paper's Eelume
    # (aiauv_description/config/eelume.yaml).
    vehicle_file: ''
    # [s] wall-clock time a started lockstep run may wait for a missing input before the node
    # exits non-zero naming the topic (30 s: far above a tick's compute time on a busy machine).
    lockstep_timeout: 30.0
    # 'qp' (default: saturation-aware, |f| <= max_thrust, unactuated directions removed),
    # 'pinv_rank' (pseudo-inverse with the unactuated directions removed, then clipped) or
    # 'pinv' (weighted pseudo-inverse with numpy's 1e-15 cut-off, then clipped: the usual
    # method, whose I-shape roll failure the paper's Sec. VI-C shows; kept for comparison).
    method: qp
    # [N] thrust limit; 0 = the vehicle file's thrusters.max_thrust (50 N, Sec. V-D), so the
    # limit has one source of truth.
    max_thrust: 0.0
    # [-] singular values of W T(q) W_f^-1/2 below this fraction of the largest are unactuated.
    # Eelume: smallest actuated ratio 0.088 (C-shape) / 0.14 (I-shape); roll ratio of an
    # I-shape bent by <= 1 deg: < 3e-3 (1e-16 when exactly straight). 0.02 separates them.
    rank_rel_tol: 0.02
    # [-] eps of the QP's eps ||g||^2 term: makes the Hessian positive definite when there are
    # more thrusters than actuated directions, small enough not to bias the wrench (< 1e-6).
    regularization: 1.0e-6
    # [-] W: weights of the wrench error [Fx, Fy, Fz, Mx, My, Mz] in the QP and in the rank
    # decision (N against N m: equal weights = 1 m as the unit length of a 3.7 m vehicle).
    wrench_weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
    # [-] W_f: cost per thruster (m values, or 1 value for all); equal thrusters, equal cost.
    thruster_weights: [1.0]
    # true: the fault-tolerant allocation (a detected fault) - every tick the allocator reads the
    # thrusters' effectiveness (position of thrusters/state, the plant's message of the same tick)
    # and allocates with T(q) diag(e), a failed thruster's measured thrust taken as known. false:
    # allocate for healthy thrusters whatever the plant says (an undetected fault; the node then
    # does not subscribe to thrusters/state). Scenarios set it from thruster_faults.detected.
    use_thruster_health: true
    # true: T(q) and the allocation's algebra run as compiled C kernels around numpy's LAPACK SVD
    # (aiauv_allocation/allocation_compiled.py, cached in $AIAUV_CACHE; the same results as the numpy
    # reference to 1e-10, about 4x faster a tick); false, or no C compiler (one warning): numpy.
    compiled: true
