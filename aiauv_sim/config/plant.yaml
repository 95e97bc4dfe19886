# Parameters of the hydrodynamic plant (aiauv_sim plant node and aiauv_sim.plant.load_plant_params,
# one source of truth). ROS 2 parameter-file format; the node is named `plant`.
# The vehicle itself (links, added mass, drag, thrusters) is in aiauv_description/config/eelume.yaml.
/**/plant:
  ros__parameters:
    # ---- node keys (read by plant_node.py; the core's loader type-checks them and leaves them) ----
    # 'lockstep' (the plant is the clock and waits for each tick's commands) or 'realtime' (wall timer).
    mode: lockstep
    # Control tick [s]: /clock, ground truth and joint states are published once per tick; 100 Hz as
    # the paper's controller (a whole number of integration steps dt).
    control_period: 0.01
    # Vehicle file; '' = the paper's Eelume (aiauv_description/config/eelume.yaml).
    vehicle_file: ''
    # Initial base position in world [m] (x along the tank, z up, water z < 0); deep enough that the
    # straight 3.4 m vehicle stays under water, and 1 m as the paper's shallowest setpoint.
    initial_position: [0.0, 0.0, -1.0]
    # Initial base roll, pitch, yaw [rad] (R = Rz Ry Rx).
    initial_rpy: [0.0, 0.0, 0.0]
    # Initial joint angles [rad]; [] = from the scenario, or zeros (straight I-shape).
    initial_joint_angles: []
    # Real time only [s]: a thruster command older than this is stale and the plant falls back to zero
    # thrust (10 control periods: a dead controller, not a late packet).
    command_timeout: 0.1
    # Lockstep only [s, wall clock]: waiting longer than this for a tick's command ends the run with an
    # error naming the missing topic (generous: a loaded 2-core machine may stall for seconds).
    lockstep_timeout: 30.0
    # [s, wall clock] after every ready topic has matched, wait this long before tick 0 (DDS discovery
    # of the reverse direction settles).
    ready_settle: 1.0
    # [s, wall clock] give up (exit 1, naming what is still unmatched) when the ready barrier has not
    # passed this long after start-up: a node that never comes up, or a miscounted topic, must end the
    # run with an error, not hang it. Start-up of seven Python nodes takes ~5-10 s on two cores.
    ready_timeout: 120.0
    # Topics (relative to the namespace) whose publishers/subscribers must have matched before tick 0;
    # the lockstep inputs of the plant and its outputs. 'topic:N' waits for N subscribers (the
    # launcher counts the recorder among them); [] = /clock and the plant's topics but thrusters/state.
    ready_topics: [thrusters/command, joints/command, ground_truth/odom, joint_states, thrusters/state]
    # Simulated time [s] after which the plant ends the run with exit 0 (lockstep: once the command of
    # that last tick is in, so every node has computed it); 0.0 = run forever (a node started by hand).
    # The launcher sets the scenario's duration.
    duration: 0.0

    # ---- integration ----
    # Fixed RK4 step [s]: the paper's 0.002 s (Sec. V-C). The stiffest mode (joint servo on the head,
    # ~56 rad/s) gives omega*dt = 0.11, far inside RK4's stability region.
    dt: 0.002
    # true: CasADi right-hand side JIT-compiled with the machine's C compiler (>100x real time);
    # false (or no compiler): numpy + Pinocchio (about 1-2x). Both give the same numbers to ~1e-10.
    compiled: true
    # Steps integrated per compiled call; 5 = one 0.01 s control period (control_period / dt).
    batch_steps: 5
    # Directory of the compiled code cache; '' = $AIAUV_CACHE (set by scripts/bootstrap.sh) or ~/.cache/aiauv.
    cache_dir: ''

    # ---- thrusters (command -> delay -> rate limit -> first-order lag -> saturation) ----
    # First-order lag [s]: small ROV thrusters reach 63 % of a thrust step in 0.1-0.2 s; 0.1 s, the
    # fast end, because Eelume's thrusters are small (50 N) and the paper's simulation assumed ideal ones.
    thruster_time_constant: 0.1
    # Rate limit [N/s]: a motor controller's ramp; 1000 N/s reverses -50 -> +50 N in 0.1 s, the same
    # time scale as the lag, so it only bites on chattering commands. .inf = off.
    thruster_rate_limit: 1000.0
    # Transport delay [s], rounded to whole steps: the paper's lab chain (Simulink -> UDP -> LabVIEW ->
    # optical fibre -> robot, Sec. VI) and its remark that "delays in the thrusters" caused
    # oscillations; two 100 Hz frames (0.02 s) of latency.
    thruster_delay: 0.02
    # Saturation [N]; 0 = the vehicle file's max_thrust (50 N, the Eelume thrusters, Sec. V-D).
    max_thrust: 0.0
    # Thruster faults, one entry per faulty thruster: '<thruster> <t [s]> <kind> [<value>]', kind
    # stuck_zero | stuck_at <thrust [N]> | loss <fraction lost, (0, 1]> | reversed; it acts from the
    # first control tick t_k >= t on (aiauv_sim/actuators.py). [] = healthy thrusters. Scenarios
    # set it from their `thruster_faults` key.
    thruster_faults: []

    # ---- joints: Eelume's internal position servos (Sec. V-A, VI-A); the controller gives only q_d ----
    # joint_kp, joint_kd and joint_torque_limit act with joint_model 'torque_pd' only (below).
    # Stiffness [N m/rad]: a geared joint module; 500 N m/rad keeps the shape under 50 N thrusts (a soft
    # 50 N m/rad servo let thrust bend the shape and change T(q)).
    joint_kp: 500.0
    # Damping [N m s/rad]. Damping ratio zeta = Kd / (2 sqrt(Kp I)) with I the joint's effective
    # inertia (base free, other joints held, added mass included): I = 0.6 kg m^2 (head joint, straight
    # shape) -> zeta = 1.4, I = 2 kg m^2 (typical) -> 0.79, I = 13 kg m^2 (mid-body yaw joint in the
    # C-shape) -> 0.31; natural frequencies 6-56 rad/s.
    joint_kd: 50.0
    # Torque limit [N m]: twice the moment of one 50 N thruster at 1 m lever, so thrust cannot bend the
    # shape, while a 45 deg step still saturates (the servo then slews at its limit).
    joint_torque_limit: 100.0
    # Which reading of the joint modules drives Eq. (1): 'torque_pd' = the torque-level servo above
    # (joint_kp, joint_kd, joint_torque_limit; joint_kd: 0 gives a torque P loop, damped by the
    # water alone); 'position' = the module closes its own position loop and the joint follows the
    # reference model qddot = omega^2 (q_d - q) + 2 zeta omega (qdot_d - qdot) whatever the
    # hydrodynamic load (no qddot_d feedforward: the joint reference carries q_d, qdot_d only); the
    # base reacts through Eq. (1) and the joint effort reported is the torque the modules must
    # deliver (unlimited: joint_torque_limit does not act). The paper says "a P controller"
    # (Sec. V-A) without saying which; 'position' is the default because it is the only reading
    # under which Sec. V-D's "thruster forces used are below 50N" holds for both laws with
    # Table II's gains (torque P: law A itself at the limit in 90 % of the C-shapes' ticks, 43 %
    # of the I-shape's; torque PD: law B 80-97 %), it is Sec. VI-A's "internal joint controllers"
    # taking q_d, and law A hardly changes with it (within 0.1 mm / 0.03 deg)
    # (scripts/study_law_b.sh --review, block servo; docs/departures.md, "Joint servos").
    joint_model: position
    # [rad/s] omega of the position model. 4.47 = sqrt(20): the joint PD of the NTNU underwater snake
    # robot (Kelasidi et al., IEEE Robot. Autom. Mag., March 2016, Eq. (20): qddot* + k_d (qdot* -
    # qdot) + k_p (q* - q), k_p = 20, k_d = 5), the same reference-model form and the predecessor of
    # Eelume. No bandwidth of Eelume's own joint modules is published that we could verify
    # (Liljeback & Mills, OCEANS 2017, was not checked for one): for Eelume it is an assumption.
    joint_bandwidth: 4.47
    # [-] zeta of the position model; 0.56 = 5 / (2 sqrt(20)), the same source's k_d (a 12 %
    # overshoot on a step); 1.0 = critically damped (no overshoot).
    joint_damping: 0.56
    # [rad/s] the position model's rate limit: the module's position loop commands the rate
    # qdot_d + omega/(2 zeta) (q_d - q), saturated here, to a rate loop (unsaturated: the model
    # above exactly). .inf = off: no joint speed of Eelume's modules could be verified.
    joint_rate_limit: .inf

    # ---- environment and "true" plant ----
    # Constant ocean current in world [m/s] (enters the drag only); the basin is still water.
    current_world: [0.0, 0.0, 0.0]
    # Factor on the vehicle file's added mass for the simulated ("true") plant; 1.0 = the controller's
    # nominal model. A scenario changes it to show robustness to model error.
    added_mass_scale: 1.0
    # Factor on the vehicle file's linear and quadratic drag for the "true" plant (1.0 = nominal).
    drag_scale: 1.0
    # Gauss-Legendre slices per link for buoyancy near the surface; 4 resolves the pitch moment of a
    # half-emerged 0.8 m link to about 1 %.
    quadrature_points: 4

    # ---- physics switches (true for every simulation; the tests switch terms off) ----
    # Linear + quadratic drag.
    enable_drag: true
    # Gravity and buoyancy.
    enable_hydrostatics: true
    # Buoyancy, added mass and drag reduced for the part of a link above the surface z = 0.
    enable_emergence: true
    # Added mass (and its Coriolis term) in the link inertias.
    enable_added_mass: true
    # Joint servos; false = free joints (zero joint torque; joint_model torque_pd only), for the
    # energy test.
    enable_joint_servos: true
