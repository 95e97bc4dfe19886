# Ground-truth relay node `ground_truth_relay`: ground_truth/odom -> estimate/odom, the
# paper's simulations "with measured velocities" (Sec. V). ROS 2 parameter file.
/**/ground_truth_relay:
  ros__parameters:
    # 'lockstep' (keep-all QoS, one estimate per ground-truth message; a rejected one repeats
    # the last good estimate) or 'realtime' (keep-last; a rejected message publishes nothing).
    mode: lockstep
    # Vehicle file (common node parameter, accepted so that every node takes the same ones;
    # the relay needs no vehicle data).
    vehicle_file: ''
    # [s] common lockstep parameter (30 s as every node's); the relay has a single input, so
    # it never waits on another.
    lockstep_timeout: 30.0
