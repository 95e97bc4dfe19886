# The Sec. VI lab variant (lab_c_shape_gsta_ekf.yaml: EKF on Qualisys poses, thruster lag and
# delay) and its law-B twin (HOSMO on the same poses) with the sensor and actuator chain
# uncertain: mocap noise 0.5-3 mm / 0.1-0.4 deg (the EKF's R follows the sensor's), latency 0-3
# frames, outliers up to 1 % of the frames, thruster delay 0-0.2 s and lag 0.05-0.2 s, and the
# hydrodynamics +-20 %. 40 draws x 2 cases = 80 samples of 900 s.
# Cost here (estimated as for paper_robustness.yaml, the EKF case about as law A): ~2 CPU
# hours, ~1 h with 2 workers on 2 idle cores.
sweep:
  name: lab_sensor_chain
  description: "Lab variant (Sec. VI), laws A and B: mocap noise/latency/outliers, thruster delay/lag, +-20 % hydrodynamics"
  cases:
    - lab_c_shape_gsta_ekf.yaml
    - {scenario: lab_c_shape_gsta_ekf.yaml, law: gsta_hosmo, name: lab_c_shape_gsta_hosmo}
  samples: 40
  sampling: lhs
  seed: 6
  divergence_threshold_m: 2.0
  record_worst: 3
  parameters:
    mocap_position_noise_std: {uniform: [0.0005, 0.003]}
    mocap_orientation_noise_std: {uniform: [0.00175, 0.007]}
    # [s] whole 10 ms ticks (mocap.yaml)
    mocap_latency: {choice: [0.0, 0.01, 0.02, 0.03]}
    mocap_outlier_probability: {uniform: [0.0, 0.01]}
    thruster_delay: {uniform: [0.0, 0.2]}
    thruster_time_constant: {uniform: [0.05, 0.2]}
    added_mass_scale: {uniform: [0.8, 1.2]}
    drag_scale: {uniform: [0.8, 1.2]}
