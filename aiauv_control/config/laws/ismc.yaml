# Law `ismc` (aiauv_control/law_ismc.py): integral sliding mode as the auv_controllers ISMC
# formulates it (velocity tracking), lifted to pose tracking through a kinematic loop, with the
# computed torque on the controller's model, a baseline. Its own parameters, parameters of the
# gsta_controller node when `law` is `ismc`. Vector keys: 1 value for all or 6 (the x, y, z and
# rotation rows). Tuned (2026-12-24) by scripts/tune.sh: the fair procedure of config/tuning/fair.yaml,
# the best of its 20 runs (run ismc-r2-02, J = 3.52; the hand-tuned start's J = 4.04); the values are
# the start's (in brackets) times the run's factors, to 4 digits.
# Each key's comment is its ROS parameter description.
/**/gsta_controller:
  ros__parameters:
    # Lambda of the kinematic loop [1/s]: pose errors decay at this rate once the velocity
    # follows its reference. Tuned 0.8381 (position) [0.5] and 0.6362 (attitude) [1.0], below
    # the velocity loop's rate.
    kinematic_gain: [0.8381, 0.8381, 0.8381, 0.6362, 0.6362, 0.6362]
    # Kp of the velocity loop [1/s] (the package's kp): e_dot = -Kp e on the model. Tuned 1.051
    # (position) [2.0] and 2.102 (attitude) [4.0] by one factor.
    kp: [1.051, 1.051, 1.051, 2.102, 2.102, 2.102]
    # rho, the sliding-mode gain [N, N m] (the package's rho): bounds the matched disturbance it
    # rejects (emergence, joint servo reaction, model errors). Tuned 5.223 N / 2.611 N m
    # [10 N / 5 N m] by one factor, against the ~50 N a thruster of the paper's limit.
    rho: [5.223, 5.223, 5.223, 2.611, 2.611, 2.611]
    # lambda, the tanh boundary-layer thickness [m/s, rad/s] (the package's gains.lambda):
    # chattering attenuation; s inside ~lambda is treated linearly (rho/lambda = 104 N s/m).
    # Not tuned.
    boundary_thickness: 0.05
