# Parameters of the vehicle visualizer (aiauv_description/visualization/visualizer_node.py, executable
# `visualizer`; core aiauv_description.visualization.scene). It draws the vehicle as
# visualization_msgs/MarkerArray on /aiauv/visualization/vehicle and publishes the URDF once on
# /robot_description. Off the critical path: keep-last inputs paired by stamp, it may skip ticks
# and never paces a run; not in the lockstep ready barrier.
/**/visualizer:
  ros__parameters:
    # --- node keys (common to all nodes) ---
    mode: lockstep            # accepted as every node does; the visualizer behaves the same in both modes
    vehicle_file: ''          # vehicle YAML ('' = the paper's eelume.yaml): the links, joints and thrusters drawn
    # --- node keys (this node) ---
    source: ground_truth      # base pose drawn: 'ground_truth' (ground_truth/odom) or 'estimate' (estimate/odom)
    ghost_joints: true        # true: the reference ghost is the whole vehicle at q_d (subscribes joint_reference); false: the base link alone
    control_period: 0.01      # [s] tick period of the run (the pipeline sets the scenario's): turns a stamp into its tick number
    input_depth: 20           # [-] keep-last depth of each input [messages]: 20 ticks to pair by stamp before an old one is dropped
    batch_period_s: 0.02      # [s] wall time slept between two reads of the inputs: one wake-up takes ~6 ticks of messages (at 3x real time) instead of one per message; < input_depth ticks
    # --- core keys (VisualizerParams) ---
    every_n_ticks: 10         # [-] draw the ticks k with k % N == 0: 10 Hz at the 0.01 s tick, smooth to the eye, a tenth of the cost
    trail_length: 300         # [points] base positions kept in the trail: 30 s at 10 Hz; 0 = no trail
    arrow_scale: 0.05         # [m/N] thruster arrow length per newton: 50 N (the Eelume's limit) = 2.5 m, 1 N = 5 cm
    arrow_diameter: 0.03      # [m] arrow shaft diameter = marker scale y and z (equal: a round arrow; viewers draw the head twice as wide)
    saturated_fraction: 0.99  # [-] |f| >= this share of the thruster's max_thrust is drawn red (saturated): the allocator clips the command at the limit and the produced thrust nears it only through the 0.1 s lag (1 % in 0.46 s, 1e-9 after 2 s)
    max_thrust: 0.0           # [N] saturation limit drawn red; 0 = the vehicle file's max_thrust per thruster (the plant's rule); the pipeline and simulate.sh pass the plant's
    trail_width: 0.01         # [m] line width of the trail
    ghost_alpha: 0.3          # [-] opacity of the reference ghost (translucent, the real vehicle stays visible through it)
