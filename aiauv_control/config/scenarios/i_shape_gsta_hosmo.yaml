# Paper case: I-shape, law gsta_hosmo (Sec. V-B3, Fig. 5e); roll is unactuated in this shape.
#
# Frames (INTERFACES.md "Conventions"): the paper's setpoints (Sec. V-B, Fig. 1) are given in
# Fossen's NED / FRD frames. They are converted ONCE, here, by a rotation of pi about x
# (x along the tank unchanged): y, pitch, yaw and the joint angles change sign (the shapes are
# NOT mirrored: a paper joint angle of +45 deg is -45 deg here), and
#     z_world = -(z_paper + d0)            (world z up, water below z = 0)
# with d0 = 1.4 m chosen so that every link centre stays at least ~0.3 m under water through
# every manoeuvre (checked with the Pinocchio model in test_scenario.py).
#
# Fig. 1 gives only the switching times (100, 300, 450, 600 s) and which DOF change; the values
# are this project's choice (paper NED values in brackets):
#   x   : 0 -> 1.0 m at 100 s -> 0.5 m at 450 s -> 0 at 600 s
#   y   : 0 -> -0.5 m at 100 s [+0.5 m] -> 0 at 600 s
#   yaw : 0 -> -30 deg at 100 s [+30 deg] -> 0 at 450 s
#   pitch: 0 -> -10 deg at 300 s [theta = +10 deg, nose up] -> 0 at 450 s
#   z   : -0.7 -> -0.9 m at 300 s [z_paper -0.7 -> -0.5] -> -0.7 m at 600 s [-0.7]
# The filter (time constants) is in trajectory.yaml.
scenario:
  name: i_shape_gsta_hosmo
  description: "I-shape, law gsta_hosmo, Sec. V"
  # c_shape | c_shape_moving_head | i_shape (Sec. V-B)
  shape: i_shape
  # gsta = law A (Sec. III-A) | gsta_hosmo = law B (Sec. III-B)
  law: gsta_hosmo
  # ground_truth (the paper's simulations: measured velocities) | ekf | hosmo
  estimator: hosmo
  # Simulated time [s]: the 900 s of Fig. 1.
  duration: 900.0
  # Seed of every random draw (mocap noise, outliers) of the run.
  seed: 1
  # Control tick [s] (INTERFACES.md default).
  control_period: 0.01
  # Controller's / HOSMO's model and the plant's nominal vehicle ('' = eelume.yaml).
  vehicle_file: ''
  # Table II gains (relative to aiauv_control/config/).
  gains_file: gains/i_shape_gsta_hosmo.yaml
  paper_frame: {d0: 1.4}
  # Tracking metrics skip the first transient_s seconds.
  metrics: {transient_s: 20.0}
  reference:
    initial: {x: 0.0, y: 0.0, z: -0.7, roll_deg: 0.0, pitch_deg: 0.0, yaw_deg: 0.0}
    changes:
      - {t: 100.0, x: 1.0, y: -0.5, yaw_deg: -30.0}
      - {t: 300.0, z: -0.9, pitch_deg: -10.0}
      - {t: 450.0, x: 0.5, yaw_deg: 0.0, pitch_deg: 0.0}
      - {t: 600.0, x: 0.0, y: 0.0, z: -0.7}
    # Sec. V-B3: all joints straight.
    joint_angles_deg: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  # The paper's Sec. V simulation models neither the thrusters nor the pose measurement: its
  # thrust is what the allocation asks (saturated at 50 N) and the HOSMO sees the exact pose.
  # So here: no thruster lag, rate limit or transport delay, and a noise-free, outlier-free mocap without
  # latency in open water (no working volume). The Sec. VI lab variant
  # (lab_c_shape_gsta_ekf.yaml) puts the tank's imperfections back.
  overrides:
    plant:
      thruster_time_constant: 0.0
      thruster_delay: 0.0
      # [N/s] 1e+9 = no rate limit: law B's observer assumes the wrench it commanded was applied
      thruster_rate_limit: 1.0e+9
    mocap:
      latency: 0.0
      position_noise_std: 0.0
      orientation_noise_std: 0.0
      outlier_probability: 0.0
      volume_enabled: false
