# Qualisys-like underwater motion capture (aiauv_sim mocap node and aiauv_sim.mocap core).
# ROS 2 parameter file: the node reads it with --params-file, the one-process run reads the same
# section with aiauv_sim.mocap.load_mocap_params(path, overrides). Units SI.
# Facts (paper Sec. VI-A): six underwater Qualisys cameras in the
# NTNU MC-lab tank (40 m long, 1.5 m deep, 6.45 m wide), working area 10 m x 1.35 m x 5.45 m
# (length x height x width); Qualisys runs at 100-200 Hz with about one frame (5-7 ms) of
# latency and sub-millimetre to millimetre noise; markers are lost outside the volume or out of
# the water.
/**/mocap:
  ros__parameters:
    # --- node keys (common to all nodes) ---
    mode: lockstep            # 'lockstep' (tick-driven, keep-all QoS) | 'realtime' (keep-last 50)
    vehicle_file: ''          # vehicle YAML; unused by mocap, declared so one launcher file fits all nodes
    seed: 0                   # [-] numpy default_rng seed of the noise/outlier draws (scenario sets it)
    lockstep_timeout: 30.0    # [s] wall; common lockstep key: one input, so never half a tick to wait for (the plant names a stall)
    # --- core keys (MocapParams) ---
    control_period: 0.01      # [s] tick period of the pipeline (must equal the plant's); frames fall on ticks
    rate: 100.0               # [Hz] frame rate; Qualisys 100-200 Hz, 100 = the tick rate; must divide 1/control_period
    latency: 0.01             # [s] delivery delay, whole ticks; ~1 frame (5-7 ms) rounded up to one 10 ms tick
    position_noise_std: 0.0005     # [m] white noise per axis; "sub-millimetre to millimetre" -> 0.5 mm
    orientation_noise_std: 0.001745  # [rad] = 0.1 deg per body axis, a small random rotation R exp(S(dtheta))
    outlier_probability: 0.001     # [-] per frame: rare marker mislabelling (one per 10 s at 100 Hz)
    outlier_min: 0.1          # [m] outlier position jump, lower bound (marker swapped for a neighbour/reflection)
    outlier_max: 0.3          # [m] outlier position jump, upper bound (~ marker-cluster size on the base)
    volume_enabled: true      # false: no dropouts at the volume's walls (e.g. the open-water Sec. V runs)
    # Working volume in world (ENU, z up, origin at the surface): 10 m along the tank (x) centred on
    # the world origin, 5.45 m across (y) centred, 1.35 m high from 5 cm below the surface down to
    # -1.40 m, i.e. 10 cm above the 1.5 m floor (the cameras' placement is not given: our choice).
    volume_min: [-5.0, -2.725, -1.40]   # [m] lower corner (x, y, z) in world
    volume_max: [5.0, 2.725, -0.05]     # [m] upper corner (x, y, z) in world
    surface_z: 0.0            # [m] water surface in world; base above it -> dropout (cameras are underwater)
    dropout_windows: []       # [s] flat pairs [t0, t1, ...]: no frame measured in [t0, t1) (the vehicle lost by the cameras; fault cases)
    sign_flip: false          # true: every other frame reports -q, the same rotation (Qualisys may flip the sign; fault cases)
