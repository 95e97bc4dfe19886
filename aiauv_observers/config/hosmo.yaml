# HOSMO node `hosmo` (aiauv_observers/hosmo.py): third-order sliding-mode observer, Eq. (28),
# on x1 = xi = [eta1, eta2 (Euler, R = Rz Ry Rx), q]. ROS 2 parameter file; the same file is
# read by aiauv_observers.hosmo.load_hosmo_params() for the one-process run. Gain files of
# aiauv_control (section `/**/hosmo:`) and scenarios override gains and L.
/**/hosmo:
  ros__parameters:
    # 'lockstep' (inputs mocap/pose, joint_states, control/wrench of tick k-1, prefilled zero)
    # or 'realtime' (step on every mocap/pose with the newest joint_states and wrench).
    mode: lockstep
    # Vehicle file for the observer's model M(q) of the input term J M^-1 tau; '' = the
    # paper's Eelume (aiauv_description/config/eelume.yaml).
    vehicle_file: ''
    # [s] wall-clock wait for a missing input of a started lockstep tick before the node
    # exits non-zero naming the topic (30 s: far above a tick's compute time on a busy machine).
    lockstep_timeout: 30.0
    # [m/s^3 | rad/s^3] Lipschitz bound L on |dF/dt| that scales the gains of Eq. (28) (see
    # `gains`): Table II's 0.1 in simulation (0.01 in the experiments); the shipped law-B
    # gain files (aiauv_control/config/gains/) set 3e-4, with their reason. One value for all
    # 6+(n-1) states, or one per state (x, y, z, roll, pitch, yaw, joint_1..); a single
    # number without brackets (L: 0.01) is taken as [0.01].
    L: [0.1]
    # 'paper' (6 L^1/3, 11 L^1/2, 6 L as printed, from the paper's ref. [34]) or 'homogeneous'
    # (Levant's 2 L^1/3, 2.12 L^2/3, 1.1 L, which scale with L as the theory says).
    gains: paper
    # [s] observer step h: the pipeline's control period (one observer step per tick).
    control_period: 0.01
    # [-] Euler substeps per h with the measurement held (1: the step law B's Eq. (35) is
    # designed on; more only reduce the discretisation error of the observer's own step).
    substeps: 1
    # 'euler' (explicit Euler, the step law B's Eq. (35) is designed on) or 'taylor'
    # (Livne-Levant's proper discretisation: removes the h/2 lag of x2_hat).
    discretization: euler
    # [-] state indices whose error e1 is wrapped to (-pi, pi]: yaw (5), the one angle that
    # turns through +-pi; x1_hat's yaw stays continuous (unwrapped).
    wrap: [5]
    # Use the joint torques of joint_states (effort) in J M^-1 tau where the vehicle reports
    # them; otherwise they act as a disturbance estimated by x3_hat. Only joint_model
    # 'torque' uses them ('rigid' has no joint rows).
    use_joint_torques: true
    # How the joints enter J M^-1 tau (must equal law B's joint_model, Eq. 35): 'rigid' = held
    # on q_d by the vehicle's stiff position servos, so a base wrench moves the base with the
    # base block J_b M_bb^-1 (the joints' own motion is left to x3_hat); 'torque' = driven by
    # the measured torques (full M^-1, Schur coupling); 'base_rows' = the literal Eq. (34)
    # with only its base rows applied: the joints accelerate by law B's w_q, base rows
    # J_b M_bb^-1 (tau_b - M_bq w_q), joint rows zero (one-process runs only: w_q is on no
    # topic, so the hosmo node refuses it). 'rigid', because the joint modules hold the shape
    # (the plant's position servo follows q_d whatever the load; the torque-PD servo's
    # 500 N m/rad within a tick); 'torque' made the observer/controller loop oscillate in yaw
    # on the torque-PD servo (docs/departures.md).
    joint_model: rigid
    # Compute the per-tick math (the input term J M^-1 tau, the measured Euler angles, zeta and
    # the estimate's quaternion) with the compiled kernels of hosmo_compiled.py (~4x faster)
    # instead of the numpy references. false: the numpy references' results; true: they differ
    # by floating-point reordering (~1e-15 a tick), which the closed loop can amplify: on the
    # I-shape, round-off of that size moves law B's micrometre z error and its allocation
    # error by up to 40 % (docs/results.md, the six cases' note 1).
    compiled_kernels: false
