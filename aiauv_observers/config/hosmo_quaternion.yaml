# Node `hosmo_quaternion` (aiauv_observers/hosmo_quaternion.py): the third-order sliding-mode
# observer of Eq. (28) on the pose with a unit-quaternion attitude, the correction applied in
# the tangent space (no Euler singularity). ROS 2 parameter file; the same file is read by the
# one-process run. Gain files of aiauv_control (section `/**/hosmo_quaternion:`) and scenarios
# override L and gains.
/**/hosmo_quaternion:
  ros__parameters:
    # 'lockstep' (inputs mocap/pose, joint_states, control/wrench of tick k-1, prefilled zero)
    # or 'realtime' (step on every mocap/pose with the newest joint_states and wrench).
    mode: lockstep
    # Vehicle file for the observer's model M_bb(q) of the input term; '' = the paper's Eelume
    # (aiauv_description/config/eelume.yaml).
    vehicle_file: ''
    # [s] wall-clock wait for a missing input of a started lockstep tick before the node exits
    # non-zero naming the topic (as the hosmo node: far above a tick's compute time).
    lockstep_timeout: 30.0
    # [m/s^3 | rad/s^3] Lipschitz bound L on |dF/dt| scaling the gains of Eq. (28), one value
    # for all 6+(n-1) states or one per state (x, y, z, attitude x, y, z, joint_1..). The
    # attitude rows are the rotation vector of the error [rad], which equals the Euler-angle
    # error to first order, so the HOSMO's L carries over: 3e-4, the value the shipped law-B
    # gain files use (config/gains/*.yaml, with the reason: scripts/study_law_b.sh --review).
    L: [0.0003]
    # 'paper' (6 L^1/3, 11 L^1/2, 6 L as printed) or 'homogeneous' (Levant's 2 L^1/3,
    # 2.12 L^2/3, 1.1 L): the printed set, as the shipped law-B gain files.
    gains: paper
    # [s] observer step h: the pipeline's control period (one observer step per tick).
    control_period: 0.01
