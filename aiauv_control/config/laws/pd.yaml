# Law `pd` (aiauv_control/law_pd.py): computed-torque PD (PID with ki > 0) with feedforward on
# the controller's model, a baseline. Its own parameters, parameters of the gsta_controller node
# when `law` is `pd`. Gains per DOF: 1 value for all or 6 (x, y, z in world; roll, pitch, yaw
# rows of the attitude error 2 eps_tilde in base_link). They set the error dynamics
# e'' + kd e' + kp e + ki int e = 0 of the model: omega_n = sqrt(kp), zeta = kd / (2 sqrt(kp)).
# Hand-tuned initial values (the C-shape case tracks under 50 N a thruster); not the fair tuning.
# Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # Proportional gain [1/s^2] (acceleration per unit error): omega_n^2. Position 1.0
    # (omega_n = 1 rad/s), attitude 4.0 (omega_n = 2 rad/s: the attitude has the larger
    # authority per newton of thrust).
    kp: [1.0, 1.0, 1.0, 4.0, 4.0, 4.0]
    # Derivative gain [1/s]: 2 zeta omega_n, critically damped (zeta = 1) with kp above.
    kd: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]
    # Integral gain [1/s^3]: removes the steady error the model mismatch leaves (emergence,
    # joint servo reaction); small against kp kd (0.1 << 2: the third pole stays slow, ~0.05 s^-1).
    ki: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
    # Allocation-error component [N or N m] above which the integral is held (conditional
    # integration); law A's value: well above the QP's residual, below a newton of shortfall.
    windup_threshold: 0.01
