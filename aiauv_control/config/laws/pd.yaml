# Law `pd` (aiauv_control/law_pd.py): computed-torque PD (PID with ki > 0) with feedforward on
# the controller's model, a baseline. Its own parameters, parameters of the gsta_controller node
# when `law` is `pd`. Gains per DOF: 1 value for all or 6 (x, y, z in world; roll, pitch, yaw
# rows of the attitude error 2 eps_tilde in base_link). They set the error dynamics
# e'' + kd e' + kp e + ki int e = 0 of the model: omega_n = sqrt(kp), zeta = kd / (2 sqrt(kp)).
# Tuned (2026-12-24) by scripts/tune.sh: the fair procedure of config/tuning/fair.yaml,
# the best of its 20 runs (run pd-r2-06, J = 3.78; the hand-tuned start's J = 4.09); the values are
# the start's (in brackets) times the run's factors, to 4 digits.
# Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # Proportional gain [1/s^2] (acceleration per unit error): omega_n^2. Position 1.481
    # (omega_n = 1.22 rad/s) [1.0], attitude 1.357 (omega_n = 1.16 rad/s) [4.0]: the tuning
    # slowed the attitude, whose reaching cost thrust energy.
    kp: [1.481, 1.481, 1.481, 1.357, 1.357, 1.357]
    # Derivative gain [1/s]: 2 zeta omega_n; zeta = 0.93 in position [2.0, zeta = 1], 1.61 in
    # attitude (over-damped) [4.0, zeta = 1].
    kd: [2.259, 2.259, 2.259, 3.75, 3.75, 3.75]
    # Integral gain [1/s^3]: removes the steady error the model mismatch leaves (emergence,
    # joint servo reaction); small against kp kd (0.1 << 3.3, 5.1: the third pole
    # stays slow, ~ki/kp = 0.07 s^-1).
    ki: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    # Allocation-error component [N or N m] above which the integral is held (conditional
    # integration); law A's value: well above the QP's residual, below a newton of shortfall.
    # ki and this threshold are not tuned (the tuning's factors: kp and kd, position and
    # attitude).
    windup_threshold: 0.01
