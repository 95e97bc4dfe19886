# Law `ismc` (aiauv_control/law_ismc.py): integral sliding mode as the auv_controllers ISMC
# formulates it (velocity tracking), lifted to pose tracking through a kinematic loop, with the
# computed torque on the controller's model, a baseline. Its own parameters, parameters of the
# gsta_controller node when `law` is `ismc`. Vector keys: 1 value for all or 6 (the x, y, z and
# rotation rows). Hand-tuned initial values (the C-shape case tracks under 50 N a thruster); not
# the fair tuning. Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # Lambda of the kinematic loop [1/s]: pose errors decay at this rate once the velocity
    # follows its reference; 0.5 (position) and 1.0 (attitude) keep it below the velocity loop.
    kinematic_gain: [0.5, 0.5, 0.5, 1.0, 1.0, 1.0]
    # Kp of the velocity loop [1/s] (the package's kp): e_dot = -Kp e on the model; 2.0, a few
    # times the kinematic loop's rate.
    kp: [2.0, 2.0, 2.0, 4.0, 4.0, 4.0]
    # rho, the sliding-mode gain [N, N m] (the package's rho): bounds the matched disturbance it
    # rejects (emergence, joint servo reaction, model errors); 10 N / 5 N m against the ~50 N a
    # thruster of the paper's limit.
    rho: [10.0, 10.0, 10.0, 5.0, 5.0, 5.0]
    # lambda, the tanh boundary-layer thickness [m/s, rad/s] (the package's gains.lambda):
    # chattering attenuation; s inside ~lambda is treated linearly (rho/lambda = 200 N s/m).
    boundary_thickness: 0.05
